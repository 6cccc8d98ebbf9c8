# Tiny tumbler for tests: ~400 soft 2 mm spheres in a 12 mm drum, seconds on one core.
name: tiny-tumbler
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
  kind: tumbler
  radius: 0.012
  length: 0.012
  fill_fraction: 0.5
  froude: 0.01
run:
  timestep_fraction: 0.15
  fill: {max_time: 0.5}
  settle: {ke_ratio: 1.0e-2, check_interval: 0.01, min_time: 0.02, max_time: 0.5}
  rotate: {spinup: 0.2, duration: 0.3}
  dump: {interval: 0.05, columns: [id, type, x, y, z, vx, vy, vz, radius]}
  thermo_interval: 0.01
