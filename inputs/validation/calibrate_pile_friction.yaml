# The pile calibration's second try (issue 19): rolling friction alone does not raise this heap
# to its measured 25.2 +/- 0.8 deg (calibrate_pile.yaml: the heap levels off at about 20 deg
# from mu_r = 0.15 to 0.3, 5 sigma short), so the sliding friction between the grains is
# calibrated on the same measured angle instead, with mu_r at the reference's 0.09 (on the
# particle radius, as its code defines it). The heap is the same (pile_base.yaml); then the
# blind drum prediction with the calibrated value (drum_prediction.yaml): no drum data is used.
# Cost: ~15 min an evaluation on one core, two side by side.
#   make calibrate   (runs calibrate_pile.yaml, then this file with --predict)
name: pile-mu-s
description: sliding friction of the reference's grains from the measured angle of their pile, mu_r = 0.09
scene: pile_base.yaml
parameters:
  material.friction: [0.1, 0.6]
targets:
  - name: pile angle
    value: 25.2
    error: 0.8
optimiser: gp
budget: 8
batch: 2
tolerance: 0.02
seed: 4
predict: [drum_prediction.yaml]
