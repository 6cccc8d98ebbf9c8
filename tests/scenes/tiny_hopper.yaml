# Tiny hopper for tests: ~600 soft 2 mm spheres, seconds on one core.
name: tiny-hopper
material:
  youngs_modulus: 1.0e6
  poisson_ratio: 0.3
  density: 2500.0
  restitution: 0.5
  friction: 0.5
  rolling_friction: 0.05
particles:
  diameter: 0.002
geometry:
  kind: hopper
  silo_diameter: 0.02
  orifice_diameter: 0.008
  fill_height: 0.02
run:
  timestep_fraction: 0.15
  fill: {max_time: 0.5}
  settle: {ke_ratio: 1.0e-2, check_interval: 0.01, min_time: 0.02, max_time: 0.5}
  discharge: {duration: 0.6, end_fraction: 0.05, record_interval: 0.005}
  thermo_interval: 0.01
