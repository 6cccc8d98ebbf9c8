"""Numbers derived from a scene: timestep, particle count, phase lengths in steps, seeds, box.

Pure functions of the validated scene (no I/O); the deck and the checks read them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from . import physics
from .scene import PACKING_FRACTION, Hopper, Scene, Tumbler

DEFAULT_TIMESTEP_FRACTION = 0.15  # of the Rayleigh time; warning above 0.2
#: Insertion packs particles loosely (random sequential insertion jams near 0.38).
INSERT_PACKING = 0.3


@dataclass(frozen=True)
class Plan:
    g: float  # m/s^2, effective gravity
    dt_rayleigh: float  # s, of the smallest particle
    dt: float  # s
    timestep_fraction: float  # dt / dt_rayleigh
    n_particles: int
    d_mean: float  # m, number-weighted mean diameter (by volume)
    m_mean: float  # kg, mean particle mass
    ke_threshold: float  # J, settle criterion
    skin: float  # m, neighbour skin
    v_expected: float  # m/s, the speed the skin and the softness check are set from
    seeds: tuple[int, int, int]
    thermo_every: int
    dump_every: int
    settle_chunk: int
    settle_min_chunks: int
    settle_max_chunks: int
    fill_chunk: int
    fill_max_chunks: int
    box: tuple[float, float, float, float, float, float]  # xlo xhi ylo yhi zlo zhi [m]
    periodic_axis: str | None
    # hopper
    insert_zlo: float = 0.0
    insert_zhi: float = 0.0
    insert_radius: float = 0.0
    silo_top: float = 0.0
    outlet_z: float = 0.0
    discharge_chunk: int = 0
    discharge_max_chunks: int = 0
    discharge_end_count: int = 0
    record_every: int = 0
    # tumbler
    omega: float = 0.0  # rad/s
    period: float = 0.0  # s per revolution
    froude: float = 0.0
    spinup_steps: int = 0
    rotate_steps: int = 0
    rotate_chunk: int = 0
    rotate_max_chunks: int = 0
    checkpoint_every: int = 0  # measuring-loop passes between restart files (0: none)
    settle_ckpt_every: int = 0  # settling chunks between restart files (0: none)
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def steps(duration: float, dt: float) -> int:
    """Whole steps covering ``duration`` seconds (at least 1)."""
    return max(1, int(math.ceil(duration / dt - 1e-9)))


def make_plan(scene: Scene) -> Plan:
    """Derive every engine-independent number the deck needs."""
    mat, parts, run = scene.material, scene.particles, scene.run
    g = scene.gravity * physics.STANDARD_GRAVITY
    dt_r = physics.rayleigh_time(parts.d_min / 2, mat.density, mat.youngs_modulus, mat.poisson_ratio)
    if run.timestep is not None:
        dt = run.timestep
    else:
        dt = (run.timestep_fraction or DEFAULT_TIMESTEP_FRACTION) * dt_r
    v_mean = parts.mean_volume()
    d_mean = (6 * v_mean / math.pi) ** (1 / 3)
    m_mean = v_mean * mat.density
    geo = scene.geometry
    n = parts.count if parts.count is not None else _fill_count(scene, v_mean)
    seeds = tuple(run.seeds) if run.seeds else tuple(physics.seeds_from(run.seed, 3))
    common = dict(
        g=g, dt_rayleigh=dt_r, dt=dt, timestep_fraction=dt / dt_r, n_particles=n,
        d_mean=d_mean, m_mean=m_mean,
        ke_threshold=run.settle.ke_ratio * n * m_mean * g * d_mean,
        seeds=seeds,
        thermo_every=steps(run.thermo_interval, dt),
        dump_every=steps(run.dump.interval, dt),
        settle_chunk=steps(run.settle.check_interval, dt),
        settle_min_chunks=int(math.ceil(run.settle.min_time / run.settle.check_interval)),
        settle_max_chunks=max(1, int(math.ceil(run.settle.max_time / run.settle.check_interval))),
        fill_chunk=steps(0.02, dt),
        fill_max_chunks=max(1, int(math.ceil(run.fill.max_time / 0.02))),
    )
    common["settle_ckpt_every"] = settle_checkpoints(run.settle.checkpoint_psteps, run.restart_interval,
                                                     common["settle_chunk"], n, common["settle_max_chunks"])
    d_max = parts.d_max
    if isinstance(geo, Hopper):
        rs = geo.silo_diameter / 2
        r_ins = rs - 0.03 * d_max  # spheres are inserted wholly inside the region
        zlo = geo.cone_height + 0.03 * d_max
        # Loose insertion: the insertion cylinder holds N particles at INSERT_PACKING.
        h_ins = n * v_mean / (INSERT_PACKING * math.pi * r_ins**2)
        zhi = zlo + h_ins
        top = geo.silo_height if geo.silo_height is not None else zhi + 2 * d_max
        outlet = -2.0 * d_max
        margin = 2 * d_max
        box = (-rs - margin, rs + margin, -rs - margin, rs + margin, outlet - 2 * d_max, top + margin)
        v_exp = math.sqrt(2 * g * max(zhi, d_max))  # free fall through the insertion height
        chunk = steps(run.discharge.record_interval * 10, dt)
        return Plan(**common, checkpoint_every=_every(run.restart_interval, chunk * dt), skin=_skin(v_exp, dt, d_max),
                    v_expected=v_exp, box=box, periodic_axis=None,
                    insert_zlo=zlo, insert_zhi=zhi, insert_radius=r_ins, silo_top=top, outlet_z=outlet,
                    discharge_chunk=chunk,
                    discharge_max_chunks=max(1, int(math.ceil(steps(run.discharge.duration, dt) / chunk))),
                    discharge_end_count=int(math.floor(run.discharge.end_fraction * n)),
                    record_every=steps(run.discharge.record_interval, dt))
    assert isinstance(geo, Tumbler)
    if geo.froude is not None:
        omega = physics.omega_from_froude(geo.froude, geo.radius, g)
    else:
        omega = physics.rpm_to_omega(geo.rpm)
    fr = physics.froude_number(omega, geo.radius, g)
    margin = 2 * d_max
    half = geo.length / 2
    periodic = "y" if geo.end_walls == "periodic" else None
    ylo, yhi = (-half, half) if periodic else (-half - margin, half + margin)
    r = geo.radius
    box = (-r - margin, r + margin, ylo, yhi, -r - margin, r + margin)
    dump_every = common["dump_every"]
    rot_chunk = dump_every * 5  # early-stop checks every 5 frames
    rot_chunks = max(1, int(math.ceil(steps(run.rotate.duration, dt) / rot_chunk)))
    v_exp = max(omega * r, math.sqrt(g * d_max)) * 3  # wall speed, avalanches a few times faster
    return Plan(**common, skin=_skin(v_exp, dt, d_max), v_expected=v_exp, box=box, periodic_axis=periodic,
                checkpoint_every=_every(run.restart_interval, rot_chunk * dt), omega=omega, period=2 * math.pi / omega, froude=fr,
                spinup_steps=steps(run.rotate.spinup, dt) if run.rotate.spinup > 0 else 0,
                rotate_steps=rot_chunk * rot_chunks, rotate_chunk=rot_chunk, rotate_max_chunks=rot_chunks)


def spinup_split(plan: Plan) -> tuple[int, int]:
    """Pure: the drum's spin-up as (full rotate chunks, remaining steps), so that a run with
    checkpoints can write them during the spin-up too, at the measuring loop's cadence."""
    if not plan.rotate_chunk:
        return 0, plan.spinup_steps
    return plan.spinup_steps // plan.rotate_chunk, plan.spinup_steps % plan.rotate_chunk


def settle_checkpoints(psteps: float | None, restart_interval: float | None, settle_chunk: int, n: int,
                       max_chunks: int) -> int:
    """Pure: settling chunks between checkpoints, one every ``psteps`` particle-steps (0: none,
    also where checkpoints are off or the settle could never reach one)."""
    if psteps is None or restart_interval is None:
        return 0
    every = max(1, int(math.ceil(psteps / (settle_chunk * n))))
    return every if every < max_chunks else 0


def _every(interval: float | None, chunk_time: float) -> int:
    """Loop passes between checkpoints for a restart interval [s] (0: no checkpoints)."""
    if interval is None:
        return 0
    return max(1, int(round(interval / chunk_time)))


def _fill_count(scene: Scene, v_particle: float) -> int:
    geo = scene.geometry
    if isinstance(geo, Hopper):
        if geo.fill_height is None:
            raise ValueError("hopper needs 'geometry.fill_height' or 'particles.count'")
        vol = geo.volume_below(geo.fill_height)
    else:
        vol = geo.fill_fraction * math.pi * geo.radius**2 * geo.length
    return max(1, int(round(PACKING_FRACTION * vol / v_particle)))


def _skin(v_expected: float, dt: float, d_max: float) -> float:
    """Neighbour skin [m]: about 25 steps of travel at the expected speed, within [0.1 d, 1 d].

    A larger skin rebuilds lists less often but carries more pairs; a particle
    crossing the skin in fewer than ~10 steps forces rebuilds every few steps.
    """
    return min(max(25 * v_expected * dt, 0.1 * d_max), 1.0 * d_max)
