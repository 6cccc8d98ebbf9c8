# End-wall study (issue 18): the reference drum (drum_base.yaml) at Fr = 1e-2 with the end
# plates L = 5, 10, 20 and 40 grain diameters apart, and with periodic ends (no plates,
# 10 d long), to measure how the plates raise the angle: tan theta(L) = tan theta_inf + b d / L
# (sidewall friction on the flowing layer) is fitted in the report. The 20 d point is drum_reference.yaml's Fr = 1e-2 point (the same
# scene: it runs once). Cost on one core, 3.8 s simulated (442 000 steps) at the 20 d drum's
# 1.16e6 particle-steps/s (drum_reference.yaml; the 5 d drum, 8 500 atoms, ran faster a
# particle, 2.7e6): 5 d ~ 25 min, 10 d (17 000 atoms) ~ 1.8 h, 20 d ~ 3.6 h, 40 d ~ 7 h,
# periodic (10 d, no plates) ~ 1.6 h.
# The 40 d drum (~4.6 core-hours at 1 g and 70 MPa, more than a session on one core) runs at
# 5 g and 7 MPa (~0.7 core-hours): the collapse across g holds at 20 d within 0.24 deg (30.63 at
# 5 g, 30.39 at 25 g) and the same drum at 7 MPa, 5 g and 20 d was measured in drum_soft.yaml
# (29.98 +/- 0.07, the 20 d partner of this point at the same stiffness and g).
#   make drum      (granflow sweep inputs/validation/drum_endwalls.yaml --out runs)
name: drum-endwalls
description: the reference drum at Fr 1e-2 against the distance between its end plates, and periodic
base: drum_base.yaml
points:
  - {geometry.length: 0.005}
  - {geometry.length: 0.010}
  - {geometry.length: 0.020}
  - {geometry.length: 0.040, gravity: 5.0, material.youngs_modulus: 7.0e+6}
  - {geometry.length: 0.010, geometry.end_walls: periodic}
slurm:
  time: "12:00:00"
