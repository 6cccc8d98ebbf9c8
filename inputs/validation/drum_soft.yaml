# Can the reference drum be run ten times softer? (issue 18 and 19: "coarsen ... stiffness only
# where a measured point shows that the coarsening does not move the angle by more than its
# error"). The slow points (Fr 1e-3: 11 s a turn, ~3.8 core-hours at 70 MPa; Fr 1e-4: ~12)
# do not fit one session on one core; at 7 MPa the Rayleigh step is sqrt(10) = 3.16x longer.
# The test: two recorded 70 MPa points of drum_reference.yaml run again at 7 MPa from the same
# seeds (fill-to-fill scatter 0.42 deg counts, since a softer fill is another fill): the most
# collisional one (Fr 0.1, 1 g, the flowing layer fastest) and the most loaded one (Fr 1e-2 at
# 5 g, five times the contact forces: overlaps at the bed's bottom ~1 % of d at 7 MPa). If both
# agree within their errors, the slow points (quasi-static, 1 g) are run at 7 MPa.
# Everything else as drum_base.yaml (E enters the deck only through the contact stiffness and
# the time step; the time step stays at 80 % of the Rayleigh time).
# Cost on one core: ~0.25 and ~0.35 core-hours of rotation plus the fill and settle.
#   granflow sweep inputs/validation/drum_soft.yaml --out runs
name: drum-soft
description: the reference drum ten times softer (7 MPa) against drum_reference's 70 MPa points, same seeds
base: drum_base.yaml
points:
  - {geometry.froude: 1.0e-1, run.seed: 106, material.youngs_modulus: 7.0e+6}
  - {geometry.froude: 1.0e-2, gravity: 5.0, run.seed: 107, material.youngs_modulus: 7.0e+6}
slurm:
  time: "04:00:00"
