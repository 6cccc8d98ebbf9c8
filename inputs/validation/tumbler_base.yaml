# Base scene of the drum study (inputs/validation/tumbler_froude.yaml sweeps Fr
# and g). Half-filled drum, 60 mm diameter, glass beads with the material of
# Sunday et al. 2020 (validation/drum_sunday2020.yaml): E 70 MPa (already
# reduced from 70 GPa there), nu 0.24, e 0.97 / 0.82 wall, mu 0.16 / 0.45 wall,
# mu_r 0.09 (LIGGGHTS rolling model cdt), no twisting friction, so LIGGGHTS.
#
# Coarsened to fit about an hour on 2 cores:
# - beads 2 mm instead of 1 mm (R/d = 15 instead of 30). The cost goes as d^-3
#   (count ~ d^-2 in a drum a fixed number of diameters long, timestep ~ d), so
#   this is 8x cheaper; it may move the angle (fewer grains across the drum,
#   relatively rougher wall): the sweep keeps one 1 mm point at Fr = 1e-2 to
#   measure how much.
# - the drum is 6 d long with periodic ends (no end caps). Measured since: the
#   reference drum is quasi-2D between walls, and rough end caps raise the angle
#   by 4-10 deg here (the rough-end points of tumbler_froude.yaml), so periodic ends
#   were the wrong shortcut for this reference; see the README's drum table.
# E is NOT softened further: at 25 g the bed pressure is ~11 kPa and the mean
#   Hertz overlap ~1 % of the radius at 70 MPa; 7 MPa would give ~5 %.
# The mono-sized beads (reference: 1.0 +/- 0.2 mm) may crystallise against the
#   wall more than a polydisperse bed; a +/-20 % distribution is a follow-up.
name: val-tumbler
engine: liggghts
gravity: 1.0
material:
  youngs_modulus: 7.0e+7     # Pa
  poisson_ratio: 0.24
  density: 2500.0            # kg/m^3
  restitution: 0.97
  friction: 0.16
  rolling_friction: 0.09
  rolling_model: cdt
  wall: {restitution: 0.82, friction: 0.45}
particles:
  diameter: 0.002            # m
geometry:
  kind: tumbler
  radius: 0.03               # m
  length: 0.012              # m (6 d), periodic along the axis
  end_walls: periodic
  fill_fraction: 0.5
  froude: 0.01               # omega^2 R / g (swept)
run:
  timestep_fraction: 0.15    # of the Rayleigh time
  seed: 5
  fill: {max_time: 0.5}
  settle: {ke_ratio: 1.0e-3, check_interval: 0.01, min_time: 0.05, max_time: 1.0}
  rotate: {spinup: 0.45, duration: 0.3}
  dump: {interval: 0.03, columns: [id, type, x, y, z, vx, vy, vz, radius]}
  thermo_interval: 0.02
