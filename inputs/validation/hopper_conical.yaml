# Conical-hopper variant of the Beverloo study: one cone half-angle at the
# middle orifice (D = 32 mm = 8 d), compared with the flat-bottomed point of
# hopper_beverloo.yaml at the same D through the Rose & Tanaka factor
# F = (tan(alpha) tan(phi_d))^(-0.35); phi_d is not known for these beads, so
# the report checks W_cone / W_flat against the band of F for phi_d 25-45 deg
# (validation/beverloo.yaml, marked "assumed").
#
# alpha = 30 deg from the vertical: the cone is (172 - 32) / 2 / tan 30 = 121 mm
# tall; the fill (170 mm above the orifice) puts ~50 mm of bed above it.
#
# Cost estimate (granflow check: 40 807 particles, dt = 2.56e-5 s):
#   fill + settle ~0.7 s + discharge 0.6 s = 1.3 s = 51 000 steps
#   -> ~2.1e9 particle-steps ~ 1040 s ~ 17 min on one core.
name: hopper-conical
description: conical hopper (30 deg half-angle) at D = 8 d against the flat silo and the cone factor
base: hopper_base.yaml
points:
  - geometry.bottom: conical
    geometry.cone_half_angle: 30.0      # deg from vertical
    geometry.orifice_diameter: 0.032    # m
    geometry.fill_height: 0.170         # m above the orifice plane
    run.discharge.duration: 0.6         # s
slurm:
  time: "00:40:00"
