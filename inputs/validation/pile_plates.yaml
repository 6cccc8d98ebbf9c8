# A heap between two plates (issue 19): the reference's drum is a thin cell, and its heap's method
# is not stated. The drum's end-wall study (drum_endwalls.yaml) puts the reference's drum angle
# where the plates would stand about 5 grains apart; if its heap was made in a cell as thin as
# its drum, the plates' friction (the stated particle-wall 0.45) holds the heap up as it holds
# the drum's bed up. This measures that, with nothing else changed from pile_base.yaml: the same
# grains, base, cylinder lift and material, the plates 5 mm (two fills), 10 mm and 15 mm apart
# (they must cut the 20 mm cylinder). An open heap of these grains reads 19.6 +/- 0.35 deg
# (pile_reference.yaml); the measurement is 25.2 +/- 0.8.
# Cost (granflow check): ~1 400 beads at 5 mm, ~2 900 at 10 mm, ~4 300 at 15 mm; minutes each.
#   make pile      (granflow sweep inputs/validation/pile_plates.yaml --out runs)
name: pile-plates
description: heaps of the reference's grains between two plates 5, 10 and 15 mm apart (the wall material), and between frictionless plates
base: pile_base.yaml
points:
  - {run.seed: 201, geometry.plate_gap: 0.005}
  - {run.seed: 202, geometry.plate_gap: 0.005}
  - {run.seed: 201, geometry.plate_gap: 0.01}
  - {run.seed: 201, geometry.plate_gap: 0.015}
  # the control: the same ridges with frictionless plates. A ridge is not a cone: plates hold a
  # heap up by their friction, and they also turn the cone into a plane slump; the frictionless
  # plates keep the second and take the first away
  - {run.seed: 201, geometry.plate_gap: 0.005, geometry.plates: frictionless}
  - {run.seed: 201, geometry.plate_gap: 0.015, geometry.plates: frictionless}
slurm:
  time: "02:00:00"
