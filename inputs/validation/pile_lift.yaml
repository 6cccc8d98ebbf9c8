# How the heap moves with the speed of the cylinder's lift, towards the quasi-static limit
# (issue 19). pile_reference.yaml measured 10 mm/s (19.63 +/- 0.35 deg over three fills,
# 19.14 +/- 0.55 for seed 201) and 20 mm/s (17.7 +/- 0.6, seed 201): the heap stood 2 deg
# lower for a lift twice as fast. The reference does not say how its heap was made, nor the
# laboratory's lift speed, so this sweep halves the speed twice on the same fill (seed 201) to
# see whether the heap rises towards the measured 25.2 +/- 0.8 deg as the lift slows; a second
# fill at 5 mm/s gives that speed's fill scatter.
# Everything else as pile_base.yaml (mu_s 0.16, mu_r 0.09 on the particle radius).
# Cost: the lift takes 4.4 s and 8.8 s of simulated time: 0.3 and 0.66 core-hours a point.
#   granflow sweep inputs/validation/pile_lift.yaml --out runs
name: pile-lift
description: the heap against the cylinder's lift speed (5 and 2.5 mm/s; pile_reference has 10 and 20)
base: pile_base.yaml
points:
  - {run.seed: 201, run.heap.lift_speed: 0.005}
  - {run.seed: 202, run.heap.lift_speed: 0.005}
  - {run.seed: 201, run.heap.lift_speed: 0.0025}
slurm:
  time: "03:00:00"
