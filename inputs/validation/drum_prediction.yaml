# The blind drum prediction (issue 19): the reference drum series at 1 g (drum_reference.yaml's
# points, each from its own fill) with the friction that `granflow calibrate
# calibrate_pile_friction.yaml --predict` sets from the pile (or calibrate_pile.yaml's rolling
# friction, where that one reaches the pile); run as the sweep
# drum-prediction-calibrated-<calibration>. Beside it in the report: the same drum at the
# nominal friction (drum_reference.yaml) and the reference's angles. Cost on one core: Fr 0.1 ~1.3 h,
# 5e-2 ~1.8 h, 1e-2 ~3.6 h, 1e-3 ~1.3 h at 7 MPa (drum_reference.yaml's measured rate).
name: drum-prediction
description: the reference drum at 1 g with the friction calibrated on the pile
base: drum_base.yaml
points:
  - {geometry.froude: 1.0e-1, run.seed: 306}
  - {geometry.froude: 5.0e-2, run.seed: 305}
  - {geometry.froude: 1.0e-2, run.seed: 301}
  # at 7 MPa, as drum_reference.yaml's slow points (drum_soft.yaml: the same angle within the errors)
  - {geometry.froude: 1.0e-3, run.seed: 303, run.rotate.spinup_turns: 0.25, run.rotate.duration_turns: 0.25,
     material.youngs_modulus: 7.0e+6}
slurm:
  time: "12:00:00"
