"""Synchronization: the constraints (16)-(18) and (27) and their registry (`constraints`,
`constraint_kinds`), the config a team agrees on (`config`), the pair's tangential law (19)-(27)
(`tangential`), and for a team of any size (docs/team-law.md) its constraint graph (`graph`), the law on
that graph (`graph_law`) and the checks of its zero set (`zero_set`)."""
