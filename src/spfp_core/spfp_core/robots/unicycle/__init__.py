"""The dynamic unicycle: its model and integrator (`model`), its path-following controller (`control`) and
the smooth bump of its singularity law (`bump`)."""
