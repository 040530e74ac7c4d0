"""Equality of two spfp_core.runs.metrics.Trace, field by field (exact)."""

from __future__ import annotations

import numpy as np

FIELDS = ("odom_t", "odom", "joint_t", "joint_q", "status_t", "status_g", "status_ev", "mode_t", "mode_a",
          "cmd_a_t", "cmd_a", "cmd_b_t", "cmd_b")  # fmt: skip


def assert_traces_equal(a, b) -> None:  # noqa: ANN001
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and np.array_equal(x, y), f
    assert a.status_constraint == b.status_constraint
    for x, y in zip(a.extra["eta"], b.extra["eta"], strict=True):
        assert np.array_equal(x, y), "eta"
