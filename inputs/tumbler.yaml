# Default tumbler: half-filled drum of 2 mm beads at Fr = 0.01 (cascading regime).
name: tumbler-default
engine: liggghts
gravity: 1.0
material:
  youngs_modulus: 5.0e6      # Pa
  poisson_ratio: 0.3
  density: 2500.0            # kg/m^3
  restitution: 0.5
  friction: 0.5
  rolling_friction: 0.05     # CDT torque on LIGGGHTS, SDS (same cap) on LAMMPS
particles:
  diameter: 0.002            # m
geometry:
  kind: tumbler
  radius: 0.03               # m
  length: 0.012              # m (6 d: leaves 2 d between the end-wall margins)
  end_walls: rough
  fill_fraction: 0.5
  froude: 0.01               # omega^2 R / g
run:
  timestep_fraction: 0.15
  rotate: {spinup: 1.0, duration: 1.0}
  dump: {interval: 0.05, columns: [id, type, x, y, z, vx, vy, vz, radius]}
