"""`make bench`: how fast the simulator, the agent and the recorder are, measured, never asserted.

`python -m heural.bench` prints the per-task table (`heural.bench.table`); `--base REV` times
this tree and git revision REV side by side on the same machine and prints the ratios
(`heural.bench.compare`, each run through `heural.bench.probe`, which times a policy's `choose`
alone and the forks in whichever tree it runs); `python -m heural.bench scale` measures each planner
for fleets of 100 to 1,600 robots and plots it (`heural.bench.scale`, with PIBT alone from
`heural.bench.solver`).
"""
