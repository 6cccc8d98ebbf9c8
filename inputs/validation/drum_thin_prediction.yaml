# The blind drum prediction from the pile's cell (issue 19): the reference drum
# (drum_base.yaml, the material as stated) with its end plates as far apart as
# `granflow calibrate calibrate_pile_plates.yaml --predict` sets from the measured pile
# (geometry.length = the calibrated plate gap), at 1 g, each point its own fill; Fr 1e-3 at
# 7 MPa with a quarter turn of spin-up and a quarter measured, as drum_thin.yaml. Run as the
# sweep drum-thin-prediction-calibrated-pile-gap; no drum data is used. Cost on one core at
# the calibrated L = 11.85 mm (granflow sweep --dry-run): Fr 0.1 ~0.4 h, 5e-2 ~0.6 h,
# 1e-2 ~1.4 h, 1e-3 ~0.7 h; ~3.1 core-hours in all.
# Answer (2026-12-24, 3.3 core-hours): 48.58, 42.60, 33.73, 28.47 deg at Fr 0.1, 5e-2, 1e-2,
# 1e-3: 6.5-8.9 deg below the reference at every Fr (the end-wall line had put Fr 1e-2 at 33.5).
name: drum-thin-prediction
description: the reference drum at 1 g with its end plates as far apart as the pile's cell
base: drum_base.yaml
points:
  - {geometry.froude: 1.0e-1, run.seed: 406}
  - {geometry.froude: 5.0e-2, run.seed: 405}
  - {geometry.froude: 1.0e-2, run.seed: 401}
  - {geometry.froude: 1.0e-3, run.seed: 403, run.rotate.spinup_turns: 0.25, run.rotate.duration_turns: 0.25,
     material.youngs_modulus: 7.0e+6}
slurm:
  time: "04:00:00"
