# How the heap moves with the pour height (issue 19 asks for it). pile_reference.yaml's pour
# (5 505 beads at 10 g/s from 20.5 mm, 5 d above the steepest heap the amount could make) left
# 199 beads scattered on the base: no heap. Here a smaller amount (the cone of 20 deg over the
# base: 3 207 beads, about the heap the cylinder lift makes) is poured from 20.5, 15 and 9.5 mm,
# the last just above that cone's top (8.6 mm; granflow refuses a pour column standing in the
# heap), at the same rate onto the same rough base, everything else as pile_base.yaml (mu_s 0.16,
# mu_r 0.09, e 0.97). A pour makes its heap in the fill, so fill.max_time covers the pour.
# Cost: ~3 min a point on one core (granflow check says up to 0.34 core-hours: the fill's and
# settle's time limits).
#   granflow sweep inputs/validation/pile_pour.yaml --out runs
name: pile-pour
description: the heap poured from 20.5, 15 and 9.5 mm (a cone of 20 deg's worth of beads)
base: pile_base.yaml
points:
  - {geometry.method: pour, geometry.heap_angle_max: 20.0, run.heap.pour_height: 0.0205, run.fill.max_time: 2.5}
  - {geometry.method: pour, geometry.heap_angle_max: 20.0, run.heap.pour_height: 0.015, run.fill.max_time: 2.5}
  - {geometry.method: pour, geometry.heap_angle_max: 20.0, run.heap.pour_height: 0.0095, run.fill.max_time: 2.5}
slurm:
  time: "01:00:00"
