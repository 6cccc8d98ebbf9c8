# The reference series in a drum 5 grains thick (issue 18): the end-wall study puts the
# reference's 41.4 deg at Fr 1e-2 where the end plates would be ~5.4 d apart. If the
# reference's drum were that thin (its thickness is not given), a 5 d drum should read the
# reference at every Fr, not only at 1e-2; if it does not, the thickness is not the whole
# difference. The same drum as drum_endwalls.yaml's 5 d point (drum_base.yaml, plates at the
# stated 0.45), each point its own fill; the slow points at 7 MPa with a quarter turn of
# spin-up and a quarter measured, as in drum_reference.yaml (drum_soft.yaml: the softer drum
# reads the same angle within its error). The Fr 1e-2 point is drum_endwalls.yaml's 5 d point
# (the same scene, so the same run: it runs once; 42.70 +/- 0.23 deg), listed here so that the
# series is whole; drum_gravity.yaml has it at 25 g.
# Cost on one core (8 500 grains, ~2.7e6 particle-steps/s): Fr 0.1 ~10 min, 5e-2 ~13 min,
# Fr 1e-3 ~10 min, 1e-4 ~35 min (granflow sweep --dry-run).
#   make drum      (granflow sweep inputs/validation/drum_thin.yaml --out runs)
name: drum-thin
description: the reference series in a drum 5 grains thick (plates 5 mm apart)
base: drum_base.yaml
points:
  - {geometry.length: 0.005, geometry.froude: 1.0e-1, run.seed: 206}
  - {geometry.length: 0.005, geometry.froude: 5.0e-2, run.seed: 205}
  - {geometry.length: 0.005}
  - {geometry.length: 0.005, geometry.froude: 1.0e-3, run.seed: 203, run.rotate.spinup_turns: 0.25,
     run.rotate.duration_turns: 0.25, material.youngs_modulus: 7.0e+6}
  - {geometry.length: 0.005, geometry.froude: 1.0e-4, run.seed: 204, run.rotate.spinup_turns: 0.25,
     run.rotate.duration_turns: 0.25, material.youngs_modulus: 7.0e+6}
  # A second fill at every Fr (the fill-to-fill scatter counted in each error bar, not
  # assumed), and Fr 1e-2 at 5 and 25 g from their own fills: the collapse across g in this
  # drum as a comparison of independent runs over the same turns (drum_gravity.yaml's 25 g
  # point replays the 1 g point's fill). Longest first, so that two workers end together;
  # ~2.5 core-hours in all (granflow sweep --dry-run).
  - {geometry.length: 0.005, geometry.froude: 1.0e-4, run.seed: 214, run.rotate.spinup_turns: 0.25,
     run.rotate.duration_turns: 0.25, material.youngs_modulus: 7.0e+6}
  - {geometry.length: 0.005, run.seed: 212}
  - {geometry.length: 0.005, geometry.froude: 5.0e-2, run.seed: 215}
  - {geometry.length: 0.005, gravity: 5.0, run.seed: 217}
  - {geometry.length: 0.005, geometry.froude: 1.0e-3, run.seed: 213, run.rotate.spinup_turns: 0.25,
     run.rotate.duration_turns: 0.25, material.youngs_modulus: 7.0e+6}
  - {geometry.length: 0.005, geometry.froude: 1.0e-1, run.seed: 216}
  - {geometry.length: 0.005, gravity: 25.0, run.seed: 218}
slurm:
  time: "02:00:00"
