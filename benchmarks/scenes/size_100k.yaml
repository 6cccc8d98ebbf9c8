# Cost-against-size probe: 100 000 beads of 2 mm in a 100 mm silo, the default
# hopper material; a short settle and 0.08 s of discharge, so that its Loop lines
# sample a dense bed at 100 k particles (about 10 min on one core).
# make bench-size (benchmarks/cost_vs_size.py) runs it and the same scene scaled down
# to 5 000 particles (count and silo diameter changed together); don't edit it
# without re-running that benchmark.
name: size-probe-100k
engine: liggghts
gravity: 1.0
material: {youngs_modulus: 5.0e6, poisson_ratio: 0.3, density: 2500.0, restitution: 0.5, friction: 0.5, rolling_friction: 0.05}
particles: {diameter: 0.002, count: 100000}
geometry: {kind: hopper, silo_diameter: 0.1, orifice_diameter: 0.012, bottom: flat}
run:
  timestep_fraction: 0.15
  settle: {ke_ratio: 1.0e-2, check_interval: 0.01, min_time: 0.03, max_time: 0.1}
  discharge: {duration: 0.08, end_fraction: 0.0, target_rel_error: null}
  restart_interval: null
