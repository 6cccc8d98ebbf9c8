# The reference series (issue 18): the dynamic angle of repose against Fr = omega^2 R / g
# at 1 g, and at Fr = 1e-2 at 5 and 25 g, in the reference's drum (drum_base.yaml), compared
# with Sunday et al. 2020 (validation/drum_sunday2020.csv).
#   make drum      (granflow sweep inputs/validation/drum_reference.yaml --out runs)
# Every point is its own fill (run.seed): the collapse across g is a comparison of independent
# runs over the same number of turns, not a replay of one fill. Fr >= 1e-2: half a turn of
# spin-up and half a turn measured (20 frames); Fr 1e-3 and 1e-4 turn slowly (11 s and 35 s a
# turn): a quarter turn of spin-up and a quarter measured, whose drift figure says whether that
# was enough. Cost (granflow check: 29 734 grains and 4 416 lining beads, dt 8.6e-6 s; this
# drum runs at 1.16e6 particle-steps/s on one core with nothing else running, 34 steps/s or
# about 1 s of simulated time an hour (python -m benchmarks.drum_ranks,
# benchmarks/results/drum_ranks.md; two ranks gain only 7 %); fill and settle about 0.3 s):
#   Fr 0.1    1.1 s a turn    ~ 1.3 h      Fr 5e-2  1.55 s    ~ 1.8 h
#   Fr 1e-2   3.5 s           ~ 3.6 h      at 5 g ~ 1.8 h, at 25 g ~ 1 h
#   Fr 1e-3   11 s            ~ 5.5 h      Fr 1e-4  35 s      ~ 17 h     (at 70 MPa)
#   in all ~ 32 core-hours (the first estimate, 13, took a smaller drum's rate). Fr 1e-3 and
#   1e-4 run at 7 MPa (below): ~1.3 and ~4 core-hours (granflow sweep --dry-run).
name: drum-reference
description: the reference drum (Sunday et al. 2020) against Froude number at 1 g, and at 5 and 25 g at Fr 1e-2
base: drum_base.yaml
points:
  # cheapest first: each finished point is a result even if the series is cut short
  - {geometry.froude: 1.0e-2, gravity: 25.0, run.seed: 108}
  - {geometry.froude: 1.0e-1, run.seed: 106}
  - {geometry.froude: 1.0e-2, gravity: 5.0, run.seed: 107}
  - {geometry.froude: 5.0e-2, run.seed: 105}
  - {geometry.froude: 1.0e-2, run.seed: 101}
  # the slow points at 7 MPa, ten times softer than the reference's 70 MPa (the time step 3.16x
  # longer): drum_soft.yaml measured that the softer drum reads the same angle at Fr 0.1 and at
  # Fr 1e-2 / 5 g, within the errors (docs/validation.md)
  - {geometry.froude: 1.0e-3, run.seed: 103, run.rotate.spinup_turns: 0.25, run.rotate.duration_turns: 0.25,
     material.youngs_modulus: 7.0e+6}
  - {geometry.froude: 1.0e-4, run.seed: 104, run.rotate.spinup_turns: 0.25, run.rotate.duration_turns: 0.25,
     material.youngs_modulus: 7.0e+6}
slurm:
  time: "12:00:00"
