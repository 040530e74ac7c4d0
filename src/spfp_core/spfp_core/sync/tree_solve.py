"""Solves with M = dG W^-1 dG^T for a constraint graph that is a tree (docs/team-law.md), in plain floats:
M is (N - 1) x (N - 1), an entry for each two edges that share a member, and its LDL^T factor taken in the
order that removes a leaf of the tree at a time has no entry that M has not (the edges at a member form a
clique of M's graph), so factor and solve cost O(sum over members of degree^2), not O((N - 1)^3)."""

from __future__ import annotations

import math


def leaf_order(ends: list[tuple[int, int]], size: int) -> list[int]:
    """The edges in the order that removes one leaf member of the tree, and its edge, at a time."""
    at: list[list[int]] = [[] for _ in range(size)]
    for e, (a, b) in enumerate(ends):
        at[a].append(e)
        at[b].append(e)
    left = [len(x) for x in at]
    done = [False] * len(ends)
    order: list[int] = []
    leaves = [v for v in range(size) if left[v] == 1]
    while leaves:
        v = leaves.pop()
        if left[v] != 1:
            continue
        e = next(f for f in at[v] if not done[f])
        done[e] = True
        order.append(e)
        left[v] -= 1
        for u in ends[e]:
            if u != v:
                left[u] -= 1
                if left[u] == 1:
                    leaves.append(u)
    if len(order) != len(ends):
        raise ValueError("the edges do not form a forest")
    return order


class TreeSystem:
    """M = dG W^-1 dG^T of the edges `ends` (member indices, edge order) with W^-1 = diag(`w_inv`):
    `factor` takes each edge's (G_a, G_b), then `solve` returns M^-1 r (edge order)."""

    def __init__(self, ends: list[tuple[int, int]], w_inv: list[float]) -> None:
        size = len(w_inv)
        order = leaf_order(ends, size)
        self.n = len(ends)
        self.ends = ends
        self.w_inv = w_inv
        self.order = order  # position k -> edge
        pos = [0] * self.n
        for k, e in enumerate(order):
            pos[e] = k
        at: list[list[int]] = [[] for _ in range(size)]
        for e, (a, b) in enumerate(ends):
            at[a].append(pos[e])
            at[b].append(pos[e])
        # later[k]: the positions after k that share a member with k (no others fill in, see above)
        later: list[set[int]] = [set() for _ in range(self.n)]
        for group in at:
            for i in group:
                for j in group:
                    if j > i:
                        later[i].add(j)
        self.later = [sorted(x) for x in later]
        self.members_at = at  # member -> positions of its edges
        self.d = [0.0] * self.n
        self.low: list[list[float]] = [[0.0] * len(x) for x in self.later]  # L[later[k][i], k]

    def factor(self, coef: list[tuple[float, float]]) -> float:
        """LDL^T of M for the edges' (G_a, G_b) (edge order); the smallest pivot of D."""
        n, order, w_inv = self.n, self.order, self.w_inv
        c = [coef[order[k]] for k in range(n)]  # by position
        ends = [self.ends[order[k]] for k in range(n)]
        a_rows: list[dict[int, float]] = [{} for _ in range(n)]  # upper part of M by position
        for k in range(n):
            (ga, gb), (a, b) = c[k], ends[k]
            a_rows[k][k] = ga * ga * w_inv[a] + gb * gb * w_inv[b]
            for j in self.later[k]:
                (ha, hb), (p, q) = c[j], ends[j]
                s = 0.0
                if a in (p, q):
                    s += ga * (ha if a == p else hb) * w_inv[a]
                if b in (p, q):
                    s += gb * (ha if b == p else hb) * w_inv[b]
                a_rows[k][j] = s
        smallest = math.inf
        for k in range(n):
            row = a_rows[k]
            dk = row[k]
            self.d[k] = dk
            smallest = min(smallest, dk)
            if not dk > 0.0:
                return dk
            nb = self.later[k]
            lk = [row.get(j, 0.0) / dk for j in nb]
            self.low[k] = lk
            for ii, i in enumerate(nb):
                li = lk[ii] * dk
                ri = a_rows[i]
                for jj in range(ii, len(nb)):
                    j = nb[jj]
                    ri[j] = ri.get(j, 0.0) - li * lk[jj]
        return smallest

    def solve(self, r: list[float]) -> list[float]:
        """M^-1 r (edge order) with the last factor."""
        n, order = self.n, self.order
        x = [r[order[k]] for k in range(n)]
        for k in range(n):
            xk = x[k]
            for ii, i in enumerate(self.later[k]):
                x[i] -= self.low[k][ii] * xk
        for k in range(n):
            x[k] /= self.d[k]
        for k in range(n - 1, -1, -1):
            s = x[k]
            for ii, i in enumerate(self.later[k]):
                s -= self.low[k][ii] * x[i]
            x[k] = s
        out = [0.0] * n
        for k in range(n):
            out[order[k]] = x[k]
        return out
