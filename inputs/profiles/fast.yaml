# fast: per experiment, the cheapest point of `make bench-stiff` that is within the
# goal of issue 7 (rate within 3 %, angle within 1 deg, |error| + 1 sigma) of that
# benchmark's reference: E = 500 MPa (100x the default beads) at 10 % of the
# Rayleigh time, five fills for the hopper, three for the drum (benchmarks/results/tradeoff_stiff.md, 2026-12-14,
# LIGGGHTS 3.8.0, default scenes).
#   hopper : the default beads (5 MPa) at 40 % of the Rayleigh time:
#            25.7x cheaper than the reference, rate +0.1 % +/- 1.8 % (4 fills)
#   tumbler: 10x stiffer beads (50 MPa) at 80 %: 16.6x cheaper, angle -0.53 +/- 0.41 deg
#            (4 fills; 60 % gives 13.5x at -0.43 +/- 0.43). The default 5 MPa beads read
#            about 1.1 deg low at any timestep, so the drum's fast setting is stiffer beads at a
#            long step: it costs less than the default scene (107 against 165 core-s) at half
#            its error.
# Tuned on the default scenes: softer grains tolerate less (make stability: 1 MPa fails at 60 %).
#   granflow run inputs/hopper.yaml --profile fast
hopper:
  run.timestep_fraction: 0.4
tumbler:
  material.youngs_modulus: 5.0e7
  run.timestep_fraction: 0.8
