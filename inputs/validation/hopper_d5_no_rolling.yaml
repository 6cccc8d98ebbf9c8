# Why the smallest Beverloo orifice (D = 5 d) runs 13 % below Beverloo with k = 1.5:
# the same point as hopper_beverloo.yaml's first, without rolling friction
# (particle-particle and, by inheritance, particle-wall mu_r = 0). If rolling
# resistance near the orifice is what raises the fitted k, this point's rate rises
# towards the Beverloo line; what is left is the soft contact or the k itself.
#   granflow sweep inputs/validation/hopper_d5_no_rolling.yaml --out runs --jobs 1
# Cost: about 20 min on one core (the D = 5 d point took 22 min beside another run).
name: hopper-d5-no-rolling
description: the D = 5 d Beverloo point without rolling friction
base: hopper_base.yaml
zip:
  geometry.orifice_diameter:  [0.020]   # m: D/d = 5
  run.discharge.duration:     [1.5]     # s
  material.rolling_friction:  [0.0]
  material.rolling_model:     [null]    # (no rolling model without rolling friction)
#
# Result (LIGGGHTS 3.8.0, 2026-12-14): 68.0 +/- 1.3 g/s, rho_b 1566 kg/m^3, 1.032 +/- 0.019
# of Beverloo (C 0.58, k 1.5), against 56.7 +/- 1.0 g/s (0.869) with mu_r = 0.09 (README).
