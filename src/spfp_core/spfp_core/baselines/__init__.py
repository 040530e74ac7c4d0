"""The baseline controllers spfp is compared with (`./spfp bench --baselines`, docs/performance.md):
time-parameterized tracking (`tracking`), regulated pure pursuit (`pure_pursuit`), the ideal team that
their references come from (`reference`), and the runs and table that compare them (`compare`)."""
