# Base scene of the Beverloo study (inputs/validation/hopper_beverloo.yaml sweeps
# the orifice). Flat-bottomed cylindrical silo, glass beads, LIGGGHTS.
#
# Coarse on purpose, so that the whole study fits about 1 h on 2 cores:
# - 4 mm beads instead of ~1 mm: every length is set in particle diameters, so
#   the particle count follows from the validity limits alone (~46 000 at any d),
#   and a larger d gives a larger Rayleigh time, hence fewer steps per second.
# - E softened from 70 GPa (glass) to 10 MPa: the timestep grows as E^(-1/2).
#   Estimated mean overlap at the bottom of the bed ~1 % of the radius
#   (Hertz, ~1.5 kPa bed pressure), the usual rule of thumb; much softer grains
#   make discharge depend on the fill height (Pongo et al. 2021); 5 MPa would
#   give ~1.9 %.
# Validity limits (validation/beverloo.yaml) for the largest orifice D = 48 mm = 12 d:
#   silo 172 mm > 2.5 D = 120 mm and > D + 30 d = 168 mm;
#   fill 110 mm: h/d = 27.5 > 20 and h/D = 2.3 > 2 (h/Ds = 0.64, so the
#   h > 1.2 Ds route is not used). The bed drops ~14 % during the largest
#   orifice's 0.5 s discharge, ending near h/D = 2.
name: val-hopper
engine: liggghts
gravity: 1.0
material:                    # glass beads: the contact set of the drum study (Sunday et al. 2020,
                             # validation/drum_sunday2020.yaml, secondary), E softened as said above
  youngs_modulus: 1.0e+7     # Pa
  poisson_ratio: 0.24
  density: 2500.0            # kg/m^3
  restitution: 0.97          # particle-particle
  friction: 0.16             # sliding, particle-particle
  rolling_friction: 0.09
  rolling_model: cdt
  wall: {restitution: 0.82, friction: 0.45}
particles:
  diameter: 0.004            # m
geometry:
  kind: hopper
  silo_diameter: 0.172       # m
  orifice_diameter: 0.032    # m (swept)
  bottom: flat
  fill_height: 0.110         # m above the orifice plane
run:
  timestep_fraction: 0.15    # of the Rayleigh time (2.6e-5 s)
  seed: 11
  fill: {max_time: 1.0}
  settle: {ke_ratio: 1.0e-3, check_interval: 0.01, min_time: 0.05, max_time: 1.0}
  discharge: {duration: 0.6, end_fraction: 0.5, record_interval: 0.005}
  thermo_interval: 0.02
