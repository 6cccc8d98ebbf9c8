# fast: the cheapest point on the Pareto front of `make bench-quick`
# (benchmarks/results/tradeoff.md, 2026-12-13, LIGGGHTS 3.8.0, default scenes).
# Against that benchmark's reference (E 10x stiffer, 10 % of the Rayleigh time):
#   hopper  9.0x cheaper, rate  +2.3 % +/- 3.9 %  (not shown to be within 3 %: single fills)
#   tumbler 9.6x cheaper, angle -1.05 +/- 0.52 deg (just outside 1 deg)
# and 2.2x / 2.5x cheaper than the default scenes' own 15 %. Tuned on the default
# scenes (E = 5 MPa): softer grains tolerate less (make stability: 1 MPa fails at 60 %).
#   granflow run inputs/hopper.yaml --profile fast
hopper:
  run.timestep_fraction: 0.4
tumbler:
  run.timestep_fraction: 0.4
