"""Scenarios and the runs made of them: the scenario files of the pair and of a team (`scenario`,
`team_scenario`), the embedded runs (`embedded`, `team_run`) and the metrics of a run (`metrics`,
`team_metrics`)."""
