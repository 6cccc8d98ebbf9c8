# Beverloo study: discharge rate of a flat-bottomed silo against orifice diameter.
#   make hopper      (granflow sweep inputs/validation/hopper_beverloo.yaml --out runs)
#   make report      (fit of W^(2/5) against D, comparison with C 0.58, k 1.5)
#
# Five orifices, D/d = 5, 6.5, 8, 10, 12 at d = 4 mm (the base scene,
# hopper_base.yaml, says why the beads are coarse and soft). D/d starts at 5,
# not 4: spheres clog an orifice under about 5 d in 3D, and a clogged run gives
# no steady rate. Silo and fill satisfy the validity limits for the largest
# orifice, so for every one (validation/beverloo.yaml).
#
# Discharge time per point: long enough for ~500+ particles to leave through
# the smallest orifice (W ~ 0.05 kg/s), short enough that the bed stays above
# h/D = 2 through the largest (W ~ 1 kg/s).
#
# Cost estimate (granflow check: 45 763 particles, dt = 2.56e-5 s; rule of thumb
# 2e6 particle-steps per second on one core; fill + settle taken as ~0.6 s):
#   D/d  5    6.5  8    10   12
#   s    2.1  1.4  1.2  1.1  1.1  simulated
#   CPU  1880 1250 1070 980  980  s
#   total ~6200 s on one core, ~55 min with --jobs 2 (an upper bound on the
#   discharge part: discharged particles are deleted; settling may take
#   longer than assumed, up to run.settle.max_time = 1 s).
name: hopper-beverloo
description: flat-bottomed silo discharge rate against orifice diameter (Beverloo)
base: hopper_base.yaml
zip:
  geometry.orifice_diameter: [0.020, 0.026, 0.032, 0.040, 0.048]   # m: D/d = 5, 6.5, 8, 10, 12
  run.discharge.duration:    [1.5, 0.8, 0.6, 0.5, 0.5]             # s
slurm:
  time: "01:00:00"
