# The honest use of calibration (issue 19): the rolling friction of the drum reference's grains
# calibrated on the measured static angle of their pile (25.2 +/- 0.8 deg,
# validation/pile_sunday2020.yaml), then a blind prediction of the drum series with it
# (drum_prediction.yaml): no drum data is used. The pile is pile_base.yaml (rolling friction on
# the particle radius, as the reference's code defines it). Cost: ~15 min an evaluation on one
# core (pile_reference.yaml), two side by side: ~1.3 h for 10; the prediction, four points of
# drum_reference.yaml's drum at 1 g, ~12 core-hours (1.3, 1.8, 3.6 and 5.5 h for Fr 0.1 to 1e-3).
# Found (2026-12-19): the heap levels off at about 20 deg from mu_r = 0.15 to 0.3, 5 sigma
# below the measured angle, and the calibration stops with "out of reach" after 4 evaluations;
# no prediction is made from it. calibrate_pile_friction.yaml calibrates the sliding friction.
#   make calibrate   (granflow calibrate inputs/validation/calibrate_pile.yaml --out runs)
name: pile-mu-r
description: rolling friction of the reference's grains from the measured angle of their pile
scene: pile_base.yaml
parameters:
  material.rolling_friction: [0.005, 0.3]   # the scene names its rolling model, which needs mu_r > 0
targets:
  - name: pile angle
    value: 25.2
    error: 0.8
optimiser: gp
budget: 10
batch: 2
tolerance: 0.01
seed: 3
predict: [drum_prediction.yaml]
