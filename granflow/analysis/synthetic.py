"""Synthetic LAMMPS ``dump custom`` files and massflow tables with known answers (SI units),
for testing an analysis: the test suite and the benchmarks use them, and so can a user.

Everything is generated from explicit parameters and a seeded RNG; nothing here
knows what the analysis will return.
"""

from __future__ import annotations

import gzip
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

AXES = "xyz"
#: in-plane axes (u, v) for each drum axis, the order granflow.analysis.repose uses
PLANE = {"x": ("y", "z"), "y": ("z", "x"), "z": ("x", "y")}


@dataclass
class SynthFrame:
    """One frame to write: columns by name (unscaled x, y, z), orthogonal or triclinic box."""

    timestep: int
    data: dict[str, np.ndarray]
    lo: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hi: tuple[float, float, float] = (1.0, 1.0, 1.0)
    tilt: tuple[float, float, float] | None = None
    time: float | None = None

    @property
    def natoms(self) -> int:
        return len(next(iter(self.data.values()))) if self.data else 0


def frame_text(fr: SynthFrame, coords: str = "x", order: list[str] | None = None,
               boundary: str = "pp pp ff", fmt: str = "%.10g") -> str:
    """The text of one frame; ``coords`` in x/xu/xs/xsu picks the coordinate convention written."""
    data = dict(fr.data)
    pos = np.column_stack([np.asarray(data.pop(c), float) for c in "xyz"]).reshape(-1, 3)
    names = {"x": ("x", "y", "z"), "xu": ("xu", "yu", "zu"), "xs": ("xs", "ys", "zs"),
             "xsu": ("xsu", "ysu", "zsu")}[coords]
    if coords in ("xs", "xsu"):
        lo = np.asarray(fr.lo)
        l = np.asarray(fr.hi) - lo
        xy, xz, yz = fr.tilt or (0.0, 0.0, 0.0)
        zs = (pos[:, 2] - lo[2]) / l[2]
        ys = (pos[:, 1] - lo[1] - zs * yz) / l[1]
        xs = (pos[:, 0] - lo[0] - ys * xy - zs * xz) / l[0]
        pos = np.column_stack([xs, ys, zs])
    for k, n in enumerate(names):
        data[n] = pos[:, k]
    cols = order if order is not None else list(data)
    # map requested order written in x/y/z terms onto the chosen names
    cols = [names["xyz".index(c)] if c in "xyz" and len(c) == 1 else c for c in cols]
    out = []
    if fr.time is not None:
        out.append(f"ITEM: TIME\n{fr.time!r}\n")
    out.append(f"ITEM: TIMESTEP\n{fr.timestep}\nITEM: NUMBER OF ATOMS\n{fr.natoms}\n")
    if fr.tilt is None:
        out.append(f"ITEM: BOX BOUNDS {boundary}\n")
        for a in range(3):
            out.append(f"{fr.lo[a]!r} {fr.hi[a]!r}\n")
    else:
        xy, xz, yz = fr.tilt
        xlo, ylo, zlo = fr.lo
        xhi, yhi, zhi = fr.hi
        xlo_b = xlo + min(0.0, xy, xz, xy + xz)
        xhi_b = xhi + max(0.0, xy, xz, xy + xz)
        ylo_b = ylo + min(0.0, yz)
        yhi_b = yhi + max(0.0, yz)
        out.append(f"ITEM: BOX BOUNDS xy xz yz {boundary}\n")
        out.append(f"{xlo_b!r} {xhi_b!r} {xy!r}\n{ylo_b!r} {yhi_b!r} {xz!r}\n{zlo!r} {zhi!r} {yz!r}\n")
    out.append("ITEM: ATOMS " + " ".join(cols) + "\n")
    if fr.natoms:
        arr = np.column_stack([data[c] for c in cols])
        line = " ".join("%d" if c in ("id", "type") else fmt for c in cols) + " \n"
        out.append("".join(line % tuple(row) for row in arr.tolist()))
    return "".join(out)


def write_dump(path: Path, frames: list[SynthFrame], gz: bool = False, **kw) -> Path:
    """Write all frames into one file (gzip if ``gz``)."""
    text = "".join(frame_text(f, **kw) for f in frames).encode()
    if gz:
        with gzip.open(path, "wb", compresslevel=1) as fh:
            fh.write(text)
    else:
        Path(path).write_bytes(text)
    return Path(path)


def write_per_frame(directory: Path, frames: list[SynthFrame], stem: str = "dump", **kw) -> list[Path]:
    """One file per frame named ``stem.<timestep>`` (unpadded, so lexical order != timestep order)."""
    paths = []
    for f in frames:
        p = Path(directory) / f"{stem}.{f.timestep}"
        p.write_text(frame_text(f, **kw))
        paths.append(p)
    return paths


# --------------------------------------------------------------------------- hopper discharge


def discharge_series(rate: float, t_total: float, dt: float, *, t_start: float, t_ramp: float,
                     t_empty: float, tau_empty: float, noise: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative discharge with a known steady rate [units/s].

    Rate ramps linearly from 0 at ``t_start`` to ``rate`` at ``t_start + t_ramp``, stays
    steady, then decays as exp(-(t - t_empty)/tau_empty) (emptying). Increments get
    multiplicative noise (relative sd ``noise``, AR(1) correlated with coefficient 0.8)
    so successive increments are correlated. Returns (t, cumulative).
    """
    t = np.arange(0.0, t_total + dt / 2, dt)
    r = np.where(t < t_start, 0.0, np.minimum(1.0, (t - t_start) / t_ramp)) * rate
    r = np.where(t > t_empty, rate * np.exp(-(t - t_empty) / tau_empty), r)
    e = np.zeros_like(t)
    w = rng.normal(size=t.size)
    for k in range(1, t.size):
        e[k] = 0.8 * e[k - 1] + math.sqrt(1 - 0.64) * w[k]
    inc = np.clip(r * dt * (1.0 + noise * e), 0.0, None)
    inc[0] = 0.0
    return t, np.cumsum(inc)


def hopper_table(rate: float, t_total: float, dt: float, particle_mass: float, *, t_start: float = 0.02,
                 t_ramp: float = 0.1, cv: float = 0.27, slow: float = 0.0, slow_tau: float = 0.1,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A massflow table of a silo still flowing, with a known steady rate [kg/s]: rows every
    ``dt`` [s] from ``dt``, particles counted per row with sd ``cv`` of the mean (rounded),
    the rate ramping up over ``t_ramp`` [s] from ``t_start`` [s]. The recorded default-hopper
    tables look like this: 8 particles a row, sd 0.27 of it, no correlation between rows.
    ``slow``: relative sd of a slow modulation of the rate (Ornstein-Uhlenbeck, correlation
    time ``slow_tau`` [s]), averaging out over the ensemble, not over one run.
    Returns (time [s], cumulative mass [kg], cumulative count)."""
    t = np.arange(1, int(round(t_total / dt)) + 1) * dt
    mean = rate * dt / particle_mass
    lam = mean * np.clip((t - t_start) / t_ramp, 0.0, 1.0)
    if slow > 0:
        phi = math.exp(-dt / slow_tau)
        x = np.empty(t.size)
        x[0] = rng.normal()
        kick = rng.normal(size=t.size) * math.sqrt(1.0 - phi * phi)
        for i in range(1, t.size):
            x[i] = phi * x[i - 1] + kick[i]
        lam = lam * (1.0 + slow * x)
    n = np.maximum(0.0, np.round(rng.normal(lam, cv * mean * np.sqrt(np.clip(lam / mean, 0.0, None)))))
    c = np.cumsum(n)
    return t, c * particle_mass, c


# --------------------------------------------------------------------------- drum bed


@dataclass
class DrumScene:
    """A drum cross-section filled below a planar (or S-shaped) surface, with flyers above it."""

    axis: str = "y"
    center: tuple[float, float] = (0.0, 0.0)  # (u, v) in PLANE[axis] order
    radius: float = 0.03
    length: float = 0.012  # axial extent between end walls [m]
    axial_lo: float = 0.0
    d: float = 0.002
    angle_deg: float = 30.0  # surface tilt from horizontal; the surface goes down towards +h
    offset: float = 0.0  # signed distance of the surface line from the drum centre, + = above
    s_amp: float = 0.0  # amplitude of an S-shaped (cubic) deviation [m]
    flyer_fraction: float = 0.04  # flyers per bed particle, above the downstream half
    gravity: tuple[float, float, float] = (0.0, 0.0, -1.0)
    spacing: float = 1.08  # lattice spacing in d
    u_surf: float = 0.3  # streamwise speed at the surface [m/s] (downslope)
    layer_d: float = 5.0  # flowing-layer thickness [d] (lab-frame zero crossing at mid-chord)
    omega: float = 2.0  # solid-body rotation rate [rad/s]
    #: the angle grows by this much from one frame to the next [deg] (a bed not yet steady)
    angle_drift_deg: float = 0.0
    #: a triangular bump on the surface line at the chord's middle [m high, m half-wide]: a
    #: surface no line describes (a clump)
    bump_height: float = 0.0
    bump_width: float = 0.0
    #: past the chord's middle the surface bends down by this much more [deg]: a flat top on a
    #: steep flank, as a cohesive clump leaves it
    bend_deg: float = 0.0
    #: the bed below the flowing layer turns at this fraction of the wall's speed (1: no slip)
    wall_slip: float = 1.0
    extras: dict = field(default_factory=dict)

    def surface_height(self, s: np.ndarray, L: float) -> np.ndarray:
        """The surface line's height above the chord frame's origin at distance ``s`` along it [m]."""
        xx = np.clip(s / L, -1, 1)
        n = self.offset + self.s_amp * (xx**3 - xx)
        if self.bump_height and self.bump_width:
            n = n + self.bump_height * np.clip(1 - np.abs(s) / self.bump_width, 0, None)
        if self.bend_deg:
            n = n - math.tan(math.radians(self.bend_deg)) * np.clip(s, 0, None)
        return n

    def frame_data(self, rng: np.random.Generator, id0: int = 1, density: float = 2500.0) -> dict[str, np.ndarray]:
        """Particle columns (id type x y z vx vy vz radius mass) for one random realisation."""
        R, d = self.radius, self.d
        a = self.spacing * d
        up = -np.asarray(self.gravity, float)
        ax = AXES.index(self.axis)
        iu, iv = (AXES.index(c) for c in PLANE[self.axis])
        up_p = np.array([up[iu], up[iv]])
        up_p /= np.linalg.norm(up_p)
        hor = np.array([up_p[1], -up_p[0]])
        th = math.radians(self.angle_deg)
        # surface tangent (pointing downslope) and outward normal in (u, v)
        tdown = math.cos(th) * hor - math.sin(th) * up_p
        nrm = math.sin(th) * hor + math.cos(th) * up_p
        L = math.sqrt(max(R**2 - self.offset**2, 1e-12))
        na = max(1, int(self.length / a))
        ks = np.arange(na) * a + rng.uniform(0, a) + self.axial_lo + d / 2
        ks = ks[ks < self.axial_lo + self.length - d / 2]
        g = np.arange(-R / a - 2, R / a + 2)
        gi, gj = np.meshgrid(g, g, indexing="ij")
        base = np.column_stack([gi.ravel(), gj.ravel()]) * a
        Ss, Ns, As, Ds = [], [], [], []
        jit = 0.04 * d
        for k_ax in ks:  # each axial layer: its own random in-plane lattice orientation and offset
            phi = rng.uniform(0, math.pi / 2)
            rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
            p = (base + rng.uniform(0, a, 2)) @ rot.T
            s_c, n_c = p[:, 0], p[:, 1]
            n_surf = self.surface_height(s_c, L)
            inside = (np.hypot(s_c, n_c) <= R - d / 2) & (n_c <= n_surf)
            m = int(inside.sum())
            Ss.append(s_c[inside] + rng.uniform(-jit, jit, m))
            Ns.append(n_c[inside] + rng.uniform(-jit, jit, m))
            As.append(np.full(m, k_ax) + rng.uniform(-jit, jit, m))
            Ds.append(n_surf[inside] - n_c[inside])
        S, N, A, depth = (np.concatenate(v) for v in (Ss, Ns, As, Ds))
        # flyers: above the surface over the downstream half, 1..6 d up
        nf = int(self.flyer_fraction * S.size)
        if nf:
            sf = rng.uniform(0.0, 0.8 * L, nf)
            nsf = self.surface_height(sf, L)
            nf_ = nsf + rng.uniform(1.0, 6.0, nf) * d
            ok = np.hypot(sf, nf_) < R - d / 2
            sf, nf_ = sf[ok], nf_[ok]
            af = rng.uniform(self.axial_lo + d / 2, self.axial_lo + self.length - d / 2, sf.size)
            S = np.concatenate([S, sf]); N = np.concatenate([N, nf_]); A = np.concatenate([A, af])
            depth = np.concatenate([depth, -np.ones(sf.size) * d])
        uv = np.outer(S, tdown) + np.outer(N, nrm)
        pos = np.zeros((S.size, 3))
        pos[:, iu] = uv[:, 0] + self.center[0]
        pos[:, iv] = uv[:, 1] + self.center[1]
        pos[:, ax] = A
        # velocities: lab-frame streamwise speed u_surf (1 - depth/delta) in the layer,
        # solid-body rotation (carrying the bed up the slope) below it
        delta = self.layer_d * d
        rel = uv  # relative to centre
        w = self.omega
        r0 = -0.5 * R * nrm  # a point deep below mid-chord: the bed there moves up-slope
        if np.dot(w * np.array([-r0[1], r0[0]]), tdown) > 0:
            w = -w
        vsb = self.wall_slip * w * np.column_stack([-rel[:, 1], rel[:, 0]])  # omega x r in (u, v)
        v_layer = np.outer(self.u_surf * (1 - np.clip(depth, 0, None) / delta), tdown)
        vuv = np.where((depth < delta)[:, None], v_layer, vsb)
        vel = np.zeros((S.size, 3))
        vel[:, iu], vel[:, iv] = vuv[:, 0], vuv[:, 1]
        n = S.size
        radius = np.full(n, d / 2)
        return {
            "id": np.arange(id0, id0 + n, dtype=float), "type": np.ones(n),
            "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2],
            "vx": vel[:, 0], "vy": vel[:, 1], "vz": vel[:, 2],
            "radius": radius, "mass": density * 4 / 3 * math.pi * radius**3,
        }

    def frames(self, n: int, seed: int, every: int = 1000) -> list[SynthFrame]:
        """``n`` independent realisations as frames, in a box enclosing the drum."""
        rng = np.random.default_rng(seed)
        ax = AXES.index(self.axis)
        iu, iv = (AXES.index(c) for c in PLANE[self.axis])
        lo = [0.0] * 3
        hi = [0.0] * 3
        lo[ax], hi[ax] = self.axial_lo, self.axial_lo + self.length
        for i, c in ((iu, self.center[0]), (iv, self.center[1])):
            lo[i], hi[i] = c - self.radius, c + self.radius
        scenes = [self if not self.angle_drift_deg else replace(self, angle_deg=self.angle_deg + k * self.angle_drift_deg)
                  for k in range(n)]
        return [SynthFrame(k * every, sc.frame_data(rng), tuple(lo), tuple(hi)) for k, sc in enumerate(scenes)]


def heap(angle_deg: float, base_radius: float, d: float, seed: int = 0, packing: float = 0.6,
         roughness: float = 0.3) -> SynthFrame:
    """A cone of beads of diameter ``d`` on the plane z = 0 about the z axis, its flank at
    ``angle_deg`` reaching the base's edge ``base_radius``: a surface layer of beads resting
    on the cone z = tan(angle) (R - rho) at random places (as many as a close-packed layer holds, their
    tops up to ``roughness`` d below the cone, as grains lie at a heap's surface), above a bulk
    of random centres at the number density of ``packing`` (overlaps allowed: a surface
    reading sees only the tops)."""
    rng = np.random.default_rng(seed)
    t = math.tan(math.radians(angle_deg))
    height = t * base_radius
    n_layer = int(1.15 * math.pi * base_radius**2 / d**2)  # a close-packed layer holds 1.155 / d^2
    rho = base_radius * np.sqrt(rng.uniform(0, 1, n_layer))
    phi = rng.uniform(0, 2 * math.pi, n_layer)
    z_layer = t * (base_radius - rho) - d / 2 - roughness * d * rng.uniform(0, 1, n_layer)
    layer = z_layer >= d / 2
    v_box = 4 * base_radius**2 * height
    n_box = int(packing * v_box / (math.pi / 6 * d**3))
    x, y = rng.uniform(-base_radius, base_radius, (2, n_box))
    z = rng.uniform(d / 2, max(height, d), n_box)
    bulk = z + 1.5 * d <= t * (base_radius - np.hypot(x, y))
    x = np.concatenate([x[bulk], (rho * np.cos(phi))[layer]])
    y = np.concatenate([y[bulk], (rho * np.sin(phi))[layer]])
    z = np.concatenate([z[bulk], z_layer[layer]])
    k = len(x)
    data = {"id": np.arange(1, k + 1, dtype=float), "type": np.ones(k), "x": x, "y": y, "z": z,
            "radius": np.full(k, d / 2)}
    return SynthFrame(0, data, lo=(-base_radius - d, -base_radius - d, -d),
                      hi=(base_radius + d, base_radius + d, height + d))


def ridge(angle_deg: float, half_width: float, gap: float, d: float, seed: int = 0, packing: float = 0.6,
          roughness: float = 0.3) -> SynthFrame:
    """A heap between two plates normal to y at y = +/- ``gap`` / 2: a ridge of beads of
    diameter ``d`` along y on the plane z = 0, its two flanks at ``angle_deg`` falling to
    x = +/- ``half_width``; a surface layer resting on z = tan(angle) (W - |x|) as in
    :func:`heap`, above a random bulk at the number density of ``packing``."""
    rng = np.random.default_rng(seed)
    t = math.tan(math.radians(angle_deg))
    height = t * half_width
    yc = gap / 2 - d / 2  # centres stay off the plates
    n_layer = int(1.15 * 2 * half_width * gap / d**2)
    x = rng.uniform(-half_width, half_width, n_layer)
    y = rng.uniform(-yc, yc, n_layer)
    z_layer = t * (half_width - np.abs(x)) - d / 2 - roughness * d * rng.uniform(0, 1, n_layer)
    layer = z_layer >= d / 2
    n_box = int(packing * 2 * half_width * gap * height / (math.pi / 6 * d**3))
    bx, by = rng.uniform(-half_width, half_width, n_box), rng.uniform(-yc, yc, n_box)
    bz = rng.uniform(d / 2, max(height, d), n_box)
    bulk = bz + 1.5 * d <= t * (half_width - np.abs(bx))
    x = np.concatenate([bx[bulk], x[layer]])
    y = np.concatenate([by[bulk], y[layer]])
    z = np.concatenate([bz[bulk], z_layer[layer]])
    k = len(x)
    data = {"id": np.arange(1, k + 1, dtype=float), "type": np.ones(k), "x": x, "y": y, "z": z,
            "radius": np.full(k, d / 2)}
    return SynthFrame(0, data, lo=(-half_width - d, -gap / 2, -d), hi=(half_width + d, gap / 2, height + d))
