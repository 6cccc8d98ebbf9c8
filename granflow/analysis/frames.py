"""Frames of a ``dump custom`` file: the box, where a frame lives in its file, and one
frame's data with columns mapped by name and coordinates unscaled (SI units: m, s, kg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from granflow.core.errors import DumpError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Box", "FrameIndex", "Frame", "normalise"]

_COORD_SETS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))
_INT_COLUMNS = {"id", "type", "mol", "proc", "procp1", "ix", "iy", "iz"}


@dataclass(frozen=True)
class Box:
    """Simulation box of one frame.

    ``lo``/``hi``: box corners (x, y, z) [length]; for a triclinic box these are the
    parallelepiped's origin and ``lo + (lx, ly, lz)``, not LAMMPS' bounding box.
    ``tilt``: (xy, xz, yz) [length] or None for an orthogonal box.
    ``boundary``: flags per axis as written by the engine, e.g. ("pp", "pp", "ff"),
    or None when the dump does not say.
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    tilt: tuple[float, float, float] | None = None
    boundary: tuple[str, str, str] | None = None

    @property
    def lengths(self) -> np.ndarray:
        """(lx, ly, lz) [length]."""
        return np.asarray(self.hi) - np.asarray(self.lo)

    def unscale(self, s: np.ndarray) -> np.ndarray:
        """Scaled coordinates (n, 3) -> unscaled (n, 3) [length]."""
        s = np.asarray(s, dtype=np.float64)
        lo = np.asarray(self.lo)
        lx, ly, lz = self.lengths
        out = np.empty_like(s)
        out[:, 0] = lo[0] + s[:, 0] * lx
        out[:, 1] = lo[1] + s[:, 1] * ly
        out[:, 2] = lo[2] + s[:, 2] * lz
        if self.tilt is not None:
            xy, xz, yz = self.tilt
            out[:, 0] += s[:, 1] * xy + s[:, 2] * xz
            out[:, 1] += s[:, 2] * yz
        return out


@dataclass(frozen=True)
class FrameIndex:
    """Where one frame lives: file, byte range of its atom lines, and its header."""

    path: str
    ordinal: int  # frame number within its file
    timestep: int
    natoms: int
    box: Box
    columns: tuple[str, ...]  # as written on the ITEM: ATOMS line
    data_start: int  # byte offset of the first atom line (uncompressed stream)
    data_end: int
    data_line: int  # 1-based line number of the first atom line
    time: float | None = None
    offset: int = 0  # byte offset of the ITEM: TIMESTEP line


@dataclass(eq=False)
class Frame:
    """One dump frame: ``data`` is (natoms, ncolumns) float64, columns named by ``columns``."""

    timestep: int
    box: Box
    columns: tuple[str, ...]
    data: np.ndarray
    time: float | None = None
    coords: str | None = None  # source coordinate convention: x, xu, xs, xsu or None
    source: str = ""
    _col: dict[str, int] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        self._col = {name: i for i, name in enumerate(self.columns)}

    @property
    def natoms(self) -> int:
        """Number of atoms (particles) in this frame."""
        return int(self.data.shape[0])

    def has(self, *names: str) -> bool:
        """True if every column in ``names`` is present."""
        return all(n in self._col for n in names)

    def column(self, name: str) -> np.ndarray:
        """One column as a 1-D float64 view; DumpError if absent."""
        try:
            return self.data[:, self._col[name]]
        except KeyError:
            raise DumpError(
                f"{self.source}: timestep {self.timestep}: no column {name!r} "
                f"(columns: {' '.join(self.columns) or 'none'})"
            ) from None

    def radii(self, diameter: float | None = None) -> np.ndarray | None:
        """Particle radii [length]: the ``radius`` column, else half the ``diameter`` column,
        else ``diameter`` / 2 for every particle when given; None if none of these exists."""
        if self.has("radius"):
            return self.column("radius")
        if self.has("diameter"):
            return 0.5 * self.column("diameter")
        if diameter is not None:
            return np.full(self.natoms, diameter / 2)
        return None

    def positions(self) -> np.ndarray:
        """(natoms, 3) unscaled positions [length]."""
        return np.column_stack([self.column(c) for c in ("x", "y", "z")])

    def to_pandas(self) -> pd.DataFrame:
        """The frame as a DataFrame; integer-valued id/type-like columns become int64."""
        import pandas as pd  # only here: pandas costs half a second to import

        df = pd.DataFrame(self.data, columns=list(self.columns))
        for name in self.columns:
            if name in _INT_COLUMNS:
                col = df[name].to_numpy()
                if np.all(np.isfinite(col)) and np.all(col == np.round(col)):
                    df[name] = col.astype(np.int64)
        return df

    def masses(self, density: float | None = None) -> np.ndarray | None:
        """Per-particle mass [kg]: the ``mass`` column, else 4/3 pi r^3 ``density`` [kg/m^3] from
        the radius (or diameter) column; None if neither is possible."""
        if self.has("mass"):
            return self.column("mass")
        r = self.radii() if density is not None else None
        return None if r is None else 4.0 / 3.0 * math.pi * r**3 * density


def normalise(index: FrameIndex, data: np.ndarray, want: Sequence[str] | None) -> Frame:
    """Map columns by name, convert coordinates to unscaled x, y, z and select ``want``."""
    cols = list(index.columns)
    coords = None
    for names in _COORD_SETS:
        if all(n in cols for n in names):
            coords = names[0]
            idx = [cols.index(n) for n in names]
            if names[0] in ("xs", "xsu"):
                data = data.copy() if not data.flags.writeable else data
                data[:, idx] = index.box.unscale(data[:, idx])
            if names[0] != "x":
                for n, new in zip(names, ("x", "y", "z")):
                    cols[cols.index(n)] = new
            break
    if want is not None:
        missing = [c for c in want if c not in cols]
        if missing:
            raise DumpError(
                f"{index.path}:{index.data_line - 1}: timestep {index.timestep}: missing column(s) "
                f"{', '.join(missing)} (columns: {' '.join(index.columns) or 'none'}; "
                f"coordinates may be x/xu/xs/xsu)"
            )
        sel = [cols.index(c) for c in want]
        data = data[:, sel]
        cols = list(want)
    return Frame(timestep=index.timestep, box=index.box, columns=tuple(cols), data=np.ascontiguousarray(data),
                 time=index.time, coords=coords, source=index.path)

