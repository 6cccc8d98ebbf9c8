# The Beverloo series of hopper_beverloo.yaml without rolling friction
# (particle-particle and, by inheritance, particle-wall mu_r = 0); every other
# setting, the fill seed included, is the same. The D = 5 d point runs 13 %
# below Beverloo with k = 1.5 with rolling friction; if rolling resistance near
# the orifice is what raises the fitted k, these rates rise towards the Beverloo
# line, most at the smallest orifice, and the fitted k falls towards 1.5.
#   granflow sweep inputs/validation/hopper_beverloo_no_rolling.yaml --out runs
#   make report   (its own Beverloo fit, next to the series with rolling friction)
# Cost: 3870 core-s measured (20 min for D = 5 d, 9-16 min for the others),
# about 35 min with --jobs 2.
name: hopper-beverloo-no-rolling
description: flat-bottomed silo discharge rate against orifice diameter, without rolling friction
base: hopper_base.yaml
zip:
  geometry.orifice_diameter: [0.020, 0.026, 0.032, 0.040, 0.048]   # m: D/d = 5, 6.5, 8, 10, 12
  run.discharge.duration:    [1.5, 0.8, 0.6, 0.5, 0.5]             # s
  material.rolling_friction: [0.0, 0.0, 0.0, 0.0, 0.0]
  material.rolling_model:    [null, null, null, null, null]        # (no rolling model without rolling friction)
slurm:
  time: "01:00:00"
#
# Result (LIGGGHTS 3.8.0, 2026-12-14; README, validation/report): every point
# within 3.5 % of Beverloo with C 0.58, k 1.5; fit C = 0.587 +/- 0.014,
# k = 1.52 +/- 0.07, against k = 1.70 +/- 0.03 with rolling friction.
