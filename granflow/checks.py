"""Checks that need derived numbers: stability, geometry that cannot work, engine capabilities.

Errors raise SceneError naming the key; soft limits emit SceneWarning.
"""

from __future__ import annotations

import warnings

from .errors import SceneError
from .physics import is_prime

#: Above this fraction of the Rayleigh time granflow warns; above 1.0 it refuses unless forced.
WARN_TIMESTEP_FRACTION = 0.2
MAX_TIMESTEP_FRACTION = 1.0
#: Deepest expected overlap (an impact at the scene's expected speed) as a fraction of the
#: particle diameter: above the first granflow warns, above the second it refuses (the
#: soft-sphere picture of small overlaps no longer holds; beads interpenetrate).
WARN_OVERLAP_FRACTION = 0.10
MAX_OVERLAP_FRACTION = 0.25


def impact_overlap_fraction(youngs_modulus: float, poisson_ratio: float, density: float,
                            diameter: float, speed: float) -> float:
    """Pure: deepest overlap / diameter of two equal spheres meeting head-on at ``speed`` [m/s]
    (undamped Hertz; E [Pa], rho [kg/m^3], d [m]). It does not depend on d: overlaps scale
    with the size."""
    from .physics import hertz_impact_overlap, sphere_mass

    r = diameter / 2
    e_eff = youngs_modulus / (2.0 * (1.0 - poisson_ratio**2))
    return hertz_impact_overlap(sphere_mass(r, density) / 2, r / 2, e_eff, speed) / diameter


def softest_modulus(youngs_modulus: float, overlap_fraction: float, limit: float) -> float:
    """Pure: the Young's modulus [Pa] at which the impact overlap falls to ``limit`` (overlap ~ E^-2/5)."""
    return youngs_modulus * (overlap_fraction / limit) ** 2.5


class SceneWarning(UserWarning):
    """A scene that will run but may give poor numbers."""


def check_scene(scene, source: str = "scene") -> None:
    from .plan import make_plan  # local: plan imports scene
    from .scene import Hopper

    def fail(key: str, msg: str) -> None:
        raise SceneError(f"{source}: {key}: {msg}")

    mat, parts, run, geo = scene.material, scene.particles, scene.run, scene.geometry
    d_max = parts.d_max

    # --- engine capabilities: refuse what an engine cannot honour
    if scene.engine == "liggghts":
        if mat.twisting_friction > 0 or (mat.wall.twisting_friction or 0) > 0:
            fail("material.twisting_friction", "LIGGGHTS 3.8.0 has no twisting friction model; "
                 "set it to 0 or use engine: lammps")
        if mat.rolling_model == "sds":
            fail("material.rolling_model", "'sds' is the LAMMPS rolling model; LIGGGHTS has cdt, epsd, epsd2")
    else:
        if mat.rolling_model in ("cdt", "epsd", "epsd2"):
            fail("material.rolling_model", f"'{mat.rolling_model}' is a LIGGGHTS model; LAMMPS has 'sds'")
    rolling = mat.rolling_friction > 0 or (mat.wall.rolling_friction or 0) > 0
    if mat.rolling_model is not None and not rolling:
        fail("material.rolling_model", "is set but rolling_friction is 0")
    if scene.engine == "liggghts" and rolling and mat.rolling_model == "epsd" and mat.rolling_damping is None:
        fail("material.rolling_damping", "rolling_model 'epsd' needs rolling_damping (eta_r)")
    if mat.rolling_damping is not None and not (scene.engine == "liggghts" and mat.rolling_model == "epsd"):
        fail("material.rolling_damping", "only used with LIGGGHTS rolling_model 'epsd'")

    # --- seeds
    if run.seeds is not None:
        if len(run.seeds) != 3:
            fail("run.seeds", f"needs 3 seeds (template, distribution, insertion), got {len(run.seeds)}")
        for s in run.seeds:
            if s <= 10000 or not is_prime(s):
                fail("run.seeds", f"{s} is not a prime above 10000 (LIGGGHTS aborts on it); "
                     "leave 'seeds' out to have good ones derived from 'seed'")

    # --- geometry against particle size
    if isinstance(geo, Hopper):
        if geo.orifice_diameter <= d_max:
            fail("geometry.orifice_diameter", f"{geo.orifice_diameter} m is not larger than the largest "
                 f"particle ({d_max} m): nothing can flow")
        if geo.orifice_diameter < 3 * d_max:
            warnings.warn(f"{source}: geometry.orifice_diameter is below 3 particle diameters: "
                          "expect clogging", SceneWarning, stacklevel=3)
        if geo.silo_diameter < 4 * d_max:
            fail("geometry.silo_diameter", f"{geo.silo_diameter} m holds fewer than 4 particles across")
        if parts.count is None and geo.fill_height is None:
            fail("geometry.fill_height", "give the bed height, or particles.count")
        if parts.count is not None and geo.fill_height is not None:
            fail("particles.count", "give particles.count or geometry.fill_height, not both")
        if geo.fill_height is not None and geo.silo_height is not None and geo.fill_height > geo.silo_height:
            fail("geometry.fill_height", f"{geo.fill_height} m is above silo_height {geo.silo_height} m")
    else:
        if geo.radius < 3 * d_max:
            fail("geometry.radius", f"{geo.radius} m is under 3 particle diameters")
        if geo.length < d_max:
            fail("geometry.length", f"{geo.length} m is shorter than one particle")
        if geo.end_walls == "periodic" and geo.length < 3 * d_max:
            fail("geometry.length", "a periodic drum needs at least 3 particle diameters along its axis")

    try:
        plan = make_plan(scene)
    except ValueError as e:
        raise SceneError(f"{source}: {e}") from None

    if isinstance(geo, Hopper) and geo.silo_height is not None and plan.insert_zhi > geo.silo_height:
        fail("geometry.silo_height", f"{geo.silo_height} m is too low: inserting {plan.n_particles} "
             f"particles loosely needs {plan.insert_zhi:.4g} m (raise it, or leave it out to size it)")
    if plan.n_particles < 1:
        fail("particles.count", "the fill gives no particles")

    # --- timestep
    f = plan.timestep_fraction
    key = "run.timestep" if run.timestep is not None else "run.timestep_fraction"
    if f > MAX_TIMESTEP_FRACTION and not run.force_timestep:
        fail(key, f"timestep {plan.dt:.3g} s is {f:.0%} of the Rayleigh time {plan.dt_rayleigh:.3g} s; "
             f"above 100 % the integration is unstable (set run.force_timestep: true to insist)")
    if f > WARN_TIMESTEP_FRACTION:
        warnings.warn(f"{source}: {key}: timestep is {f:.0%} of the Rayleigh time "
                      f"(> {WARN_TIMESTEP_FRACTION:.0%}); contacts may be poorly resolved",
                      SceneWarning, stacklevel=3)
    # --- softness: the overlap of an impact at the speed the plan expects (free fall through
    # the insertion height in a hopper, a few times the wall speed in a drum)
    ov = impact_overlap_fraction(mat.youngs_modulus, mat.poisson_ratio, mat.density, plan.d_mean, plan.v_expected)
    if ov > MAX_OVERLAP_FRACTION:
        fail("material.youngs_modulus",
             f"{mat.youngs_modulus:.3g} Pa is too soft for this scene: beads meeting at "
             f"{plan.v_expected:.2g} m/s would overlap {ov:.1%} of their diameter (Hertz impact), above the "
             f"{MAX_OVERLAP_FRACTION:.0%} granflow accepts; use at least "
             f"{softest_modulus(mat.youngs_modulus, ov, MAX_OVERLAP_FRACTION):.2g} Pa")
    if ov > WARN_OVERLAP_FRACTION:
        warnings.warn(f"{source}: material.youngs_modulus: beads meeting at {plan.v_expected:.2g} m/s overlap "
                      f"{ov:.1%} of their diameter (> {WARN_OVERLAP_FRACTION:.0%}); the bed is much softer than "
                      f"the material (at least {softest_modulus(mat.youngs_modulus, ov, WARN_OVERLAP_FRACTION):.2g} "
                      "Pa keeps it under)", SceneWarning, stacklevel=3)
    if plan.dump_every > 0 and run.dump.interval < plan.dt:
        fail("run.dump.interval", f"{run.dump.interval} s is shorter than the timestep {plan.dt:.3g} s")
