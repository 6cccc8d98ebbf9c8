# The pile calibration's third try (issue 19): the cell, not the grains. Neither rolling
# friction (calibrate_pile.yaml: the open heap levels off near 20 deg) nor the stated sliding
# friction raises an open heap of the reference's grains to its measured 25.2 +/- 0.8 deg, but
# two plates of the wall material do (pile_plates.yaml: 27 deg with the plates 5 mm apart). The
# reference's drum is a thin cell whose thickness is not given; if its pile was made in the
# same kind of cell, the pile alone says how thin. This calibrates the distance between the
# plates on the measured pile angle, with the material as stated (mu_s 0.16, mu_r 0.09 on the
# particle radius, the plates at the particle-wall 0.45), and then predicts the drum series
# in a drum of that thickness (drum_thin_prediction.yaml): no drum data is used for it.
# Cost: 2-7 min an evaluation on one core (1 300-4 300 beads); 0.8 core-hours for the 8.
# Answer (2026-12-24): 11.85 mm [8.67, 15], the interval reaching the upper bound.
#   make calibrate   (granflow calibrate inputs/validation/calibrate_pile_plates.yaml --out runs --predict)
name: pile-gap
description: the thickness of the reference's cell from the measured angle of its pile, the material as stated
scene: pile_base.yaml
parameters:
  geometry.plate_gap: [0.0045, 0.015]
targets:
  - name: pile angle
    value: 25.2
    error: 0.8
optimiser: gp
budget: 8
batch: 2
tolerance: 0.0005
seed: 5
predict:
  - {sweep: drum_thin_prediction.yaml, set: {geometry.length: geometry.plate_gap}}
