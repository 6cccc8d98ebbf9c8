# Default hopper: flat-bottomed cylindrical silo discharging 2 mm glass-like beads.
# Small enough for a laptop (about 5 000 particles, a few minutes on one core).
name: hopper-default
engine: liggghts
gravity: 1.0                 # multiples of g = 9.80665 m/s^2
material:
  youngs_modulus: 5.0e6      # Pa (softened; see the benchmark for what this costs in accuracy)
  poisson_ratio: 0.3
  density: 2500.0            # kg/m^3
  restitution: 0.5
  friction: 0.5
  rolling_friction: 0.05     # CDT torque on LIGGGHTS, SDS (same cap) on LAMMPS
particles:
  diameter: 0.002            # m
geometry:
  kind: hopper
  silo_diameter: 0.04        # m
  orifice_diameter: 0.012    # m (6 d)
  bottom: flat
  fill_height: 0.035         # m
run:
  timestep_fraction: 0.15    # of the Rayleigh time
  settle: {ke_ratio: 1.0e-3, check_interval: 0.01, max_time: 1.5}
  discharge: {duration: 1.5, end_fraction: 0.1, record_interval: 0.005}
