# Drum study: dynamic angle of repose against Froude number Fr = omega^2 R / g,
# and the collapse of the angle on Fr at g = 1, 5 and 25 (Brucks et al. 2007);
# compared with Sunday et al. 2020 (validation/drum_sunday2020.csv).
#   make tumbler     (granflow sweep inputs/validation/tumbler_froude.yaml --out runs)
#
# Rotation is set in turns, not seconds: spin-up over 45 deg of drum rotation
# (at least 0.4 s), then the analysed window over 30 deg (at least 0.3 s) with
# 10 dump frames. At Fr = 1e-4 that is 7.3 s of simulated time; at Fr = 0.1,
# 0.7 s. The base scene (tumbler_base.yaml) says why the beads are 2 mm.
#
# Cost estimate (granflow check: 2 430 particles at d = 2 mm, dt = 4.84e-6 s;
# 9 720 at d = 1 mm, dt = 2.42e-6 s; 2e6 particle-steps per second on one core;
# fill + settle taken as ~0.4 s per point):
#   Fr 1e-4 (g 1)  7.7 s simulated      ~ 1930 s   <- the long one
#   Fr 1e-3 (g 1)  2.75 s               ~  690 s
#   Fr 1e-2 (g 1)  1.15 s               ~  290 s
#   Fr 5e-2, 0.1   1.1 s each           ~  280 s each
#   Fr 1e-2 at g 5, 25   1.1 s each     ~  280 s each
#   Fr 1e-2, d = 1 mm    1.15 s         ~ 2310 s  (size check)
#   Fr 1e-3, 1e-2, 0.1 with rough end caps  ~ 700 + 300 + 280 s  (end-wall check)
#   Fr 1e-2, rough end caps, rolling model epsd2  ~ 300 s  (rolling-model check)
#   total ~6300 s on one core, ~55 min with --jobs 2 (the 1 mm and the Fr 1e-4
#   points start first, side by side); without the 1 mm point ~35 min.
name: tumbler-froude
description: drum dynamic angle of repose against Froude number at 1, 5 and 25 g
base: tumbler_base.yaml
points:
  # longest first, so that a pool of 2 finishes them together (points are identified by
  # content, not by order): the 1 mm size check (~2300 s) and Fr = 1e-4 (~1900 s)
  # size check: the reference's 1 mm beads at Fr = 1e-2 (drum 6 d long)
  - {geometry.froude: 1.0e-2, gravity: 1.0, run.rotate.spinup: 0.45, run.rotate.duration: 0.3, run.dump.interval: 0.03,
     particles.diameter: 0.001, geometry.length: 0.006}
  - {geometry.froude: 1.0e-4, gravity: 1.0, run.rotate.spinup: 4.4, run.rotate.duration: 2.9, run.dump.interval: 0.29}
  - {geometry.froude: 1.0e-3, gravity: 1.0, run.rotate.spinup: 1.4, run.rotate.duration: 0.95, run.dump.interval: 0.095}
  - {geometry.froude: 1.0e-2, gravity: 1.0, run.rotate.spinup: 0.45, run.rotate.duration: 0.3, run.dump.interval: 0.03}
  - {geometry.froude: 5.0e-2, gravity: 1.0, run.rotate.spinup: 0.4, run.rotate.duration: 0.3, run.dump.interval: 0.03}
  - {geometry.froude: 1.0e-1, gravity: 1.0, run.rotate.spinup: 0.4, run.rotate.duration: 0.3, run.dump.interval: 0.03}
  # end-wall check: the same drum with rough rotating end caps instead of periodic ends
  # (wall friction 0.45), to measure how much the choice of ends moves the angle
  - {geometry.froude: 1.0e-3, gravity: 1.0, run.rotate.spinup: 1.4, run.rotate.duration: 0.95, run.dump.interval: 0.095,
     geometry.end_walls: rough}
  - {geometry.froude: 1.0e-2, gravity: 1.0, run.rotate.spinup: 0.45, run.rotate.duration: 0.3, run.dump.interval: 0.03,
     geometry.end_walls: rough}
  - {geometry.froude: 1.0e-1, gravity: 1.0, run.rotate.spinup: 0.4, run.rotate.duration: 0.3, run.dump.interval: 0.03,
     geometry.end_walls: rough}
  # rolling-model check: rough ends and LIGGGHTS' elastic-plastic spring-dashpot rolling
  # model (epsd2) instead of the constant torque (cdt), same mu_r
  - {geometry.froude: 1.0e-2, gravity: 1.0, run.rotate.spinup: 0.45, run.rotate.duration: 0.3, run.dump.interval: 0.03,
     geometry.end_walls: rough, material.rolling_model: epsd2}
  # the collapse on Fr: same Fr at 5 and 25 g (and 1 g above)
  - {geometry.froude: 1.0e-2, gravity: 5.0, run.rotate.spinup: 0.4, run.rotate.duration: 0.3, run.dump.interval: 0.03}
  - {geometry.froude: 1.0e-2, gravity: 25.0, run.rotate.spinup: 0.4, run.rotate.duration: 0.3, run.dump.interval: 0.03}
slurm:
  time: "02:00:00"
