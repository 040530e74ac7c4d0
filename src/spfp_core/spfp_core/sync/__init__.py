"""The synchronization of a team of any size (docs/team-law.md): its constraint graph (`graph`), the
tangential law on that graph (`graph_law`, the paper's (19)/(26) and (27) for N members) and the checks of
the team's zero set (`zero_set`)."""
