"""Streaming reader for LAMMPS / LIGGGHTS ``dump custom`` text files.

One file with many frames, one file per frame (glob patterns such as ``dump.*``),
or both; ``.gz`` files (detected by their magic bytes) too. Each file is scanned
once to index its frames (byte offsets of the atom block, atom count, timestep,
box); a frame's atom block is parsed only when the frame is asked for, so memory
stays near one frame whatever the file size.

Conventions (see ``analysis/README.md``):

* Columns are mapped by name from the ``ITEM: ATOMS`` line, in any order.
* Coordinates always come out as unscaled ``x, y, z`` [length unit of the run,
  m for granflow]. The source convention is picked in the order ``x`` (wrapped),
  ``xu`` (unwrapped), ``xs`` (scaled), ``xsu`` (scaled unwrapped); scaled ones are
  converted with the frame's box, triclinic tilt included. ``Frame.coords`` names
  the convention used. Other coordinate columns present keep their own names.
* ``ITEM: TIME`` (``dump_modify time yes``) gives ``Frame.time`` [s]; else it is None.
* A last frame that is cut short (interrupted run) is skipped with a warning;
  anything else malformed raises :class:`granflow.errors.DumpError` naming file and line.
"""

from __future__ import annotations

import glob
import gzip
import io
import os
import warnings
from dataclasses import dataclass, field
from typing import Iterable, Iterator, Sequence

import numpy as np
import pandas as pd

from granflow.errors import DumpError

__all__ = ["Box", "Frame", "FrameIndex", "DumpSeries", "read_frames", "index_file", "expand_paths"]

_CHUNK = 1 << 22  # bytes read per step while indexing (4 MiB)
_HEADER_CAP = 4096  # bytes kept of a non-ATOMS item's body
_SMALL_FRAME = 1000  # atoms below which numpy parses the block instead of pandas
_COORD_SETS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))
_INT_COLUMNS = {"id", "type", "mol", "proc", "procp1", "ix", "iy", "iz"}
PathLike = str | os.PathLike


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
        df = pd.DataFrame(self.data, columns=list(self.columns))
        for name in self.columns:
            if name in _INT_COLUMNS:
                col = df[name].to_numpy()
                if np.all(np.isfinite(col)) and np.all(col == np.round(col)):
                    df[name] = col.astype(np.int64)
        return df


# --------------------------------------------------------------------------- indexing


def _open_binary(path: str):
    """Open a dump for binary reading; gzip by magic bytes."""
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rb")
    return open(path, "rb")


@dataclass
class _Item:
    name: str  # text after "ITEM: "
    offset: int
    line: int
    body_start: int
    body_end: int = -1
    newlines: int = 0
    tail: bool = False  # body has bytes after its last newline (only possible at EOF)
    cut: bool = False  # the item line itself has no newline (file ends inside it)
    body: bytes = b""


def _scan_items(fh, path: str) -> list[_Item]:
    """Scan a binary stream for ``ITEM:`` lines; count the lines of each item's body."""
    items: list[_Item] = []
    base = 0  # absolute offset of buf[0]; buf always starts at a line start
    ln = 1  # line number of buf[0]
    carry = b""
    first = True
    cur: _Item | None = None
    while True:
        chunk = fh.read(_CHUNK)
        eof = not chunk
        buf = carry + chunk
        if first and (buf or eof):
            if buf.lstrip()[:5] != b"ITEM:":
                head = buf[:80].split(b"\n", 1)[0]
                try:
                    shown = repr(head.decode("ascii"))
                except UnicodeDecodeError:
                    shown = "binary data"
                if not buf.strip():
                    shown = "an empty file"
                raise DumpError(f"{path}:1: not a LAMMPS/LIGGGHTS dump file (expected 'ITEM: TIMESTEP', got {shown})")
            first = False
        end = len(buf) if eof else buf.rfind(b"\n") + 1
        if end == 0 and not eof:  # no complete line yet: read more
            carry = buf
            continue
        pos = 0
        while pos < end:
            if pos == 0 and buf.startswith(b"ITEM:"):
                nxt = 0
            else:
                j = buf.find(b"\nITEM:", max(pos - 1, 0), end)
                nxt = j + 1 if j >= 0 else -1
            seg_end = nxt if nxt >= 0 else end
            if seg_end > pos:
                n = buf.count(b"\n", pos, seg_end)
                if cur is not None:
                    cur.newlines += n
                    if eof and nxt < 0:
                        cur.tail = bool(buf[buf.rfind(b"\n", pos, seg_end) + 1 if n else pos:seg_end].strip())
                    if not cur.name.startswith("ATOMS") and len(cur.body) < _HEADER_CAP:
                        cur.body += buf[pos:min(seg_end, pos + _HEADER_CAP)]
                ln += n
            if nxt < 0:
                break
            le = buf.find(b"\n", nxt, end)
            le = end if le < 0 else le
            if cur is not None:
                cur.body_end = base + nxt
            name = buf[nxt + 5:le].decode("ascii", "replace").strip()
            cur = _Item(name=name, offset=base + nxt, line=ln, body_start=base + min(le + 1, end), cut=le >= end)
            items.append(cur)
            if le < end:
                ln += 1
            pos = le + 1
        base += end
        carry = buf[end:]
        if eof:
            break
    if cur is not None:
        cur.body_end = base
    return items


def _body_lines(item: _Item) -> list[str]:
    return item.body.decode("ascii", "replace").split()


def _parse_box(item: _Item, path: str) -> Box:
    words = item.name.split()[2:]  # after "BOX BOUNDS"
    tilt_names = [w for w in words if w in ("xy", "xz", "yz")]
    flags = [w for w in words if w not in ("xy", "xz", "yz")]
    if "abc" in words or "origin" in words:
        raise DumpError(f"{path}:{item.line}: general triclinic boxes ('{item.name}') are not supported")
    ncol = 3 if tilt_names else 2
    lines = item.body.decode("ascii", "replace").splitlines()[:3]
    try:
        vals = [[float(v) for v in ln.split()] for ln in lines]
    except ValueError:
        raise DumpError(f"{path}:{item.line + 1}: malformed BOX BOUNDS values") from None
    if len(vals) < 3 or any(len(v) != ncol for v in vals):
        raise DumpError(f"{path}:{item.line + 1}: BOX BOUNDS needs 3 lines of {ncol} numbers")
    boundary = tuple(flags) if len(flags) == 3 else None
    if not tilt_names:
        lo = tuple(v[0] for v in vals)
        hi = tuple(v[1] for v in vals)
        return Box(lo, hi, None, boundary)  # type: ignore[arg-type]
    xy, xz, yz = vals[0][2], vals[1][2], vals[2][2]
    xlo = vals[0][0] - min(0.0, xy, xz, xy + xz)
    xhi = vals[0][1] - max(0.0, xy, xz, xy + xz)
    ylo = vals[1][0] - min(0.0, yz)
    yhi = vals[1][1] - max(0.0, yz)
    return Box((xlo, ylo, vals[2][0]), (xhi, yhi, vals[2][1]), (xy, xz, yz), boundary)  # type: ignore[arg-type]


def _one_number(item: _Item, path: str, kind: type):
    words = _body_lines(item)
    try:
        return kind(words[0]) if len(words) == 1 else kind("x")
    except ValueError:
        shown = " ".join(words)[:40]
        raise DumpError(f"{path}:{item.line + 1}: bad value after 'ITEM: {item.name}': {shown!r}") from None


_HEADER_LINES = {"UNITS": 1, "TIME": 1, "TIMESTEP": 1, "NATOMS": 1, "BOX": 3}


def _item_key(name: str) -> str:
    if name.startswith("NUMBER OF ATOMS"):
        return "NATOMS"
    if name.startswith("BOX BOUNDS"):
        return "BOX"
    first = name.split()[0] if name else ""
    return first if first in ("UNITS", "TIME", "TIMESTEP", "ATOMS") else name


def index_file(path: PathLike) -> list[FrameIndex]:
    """Index every complete frame of one dump file (plain or gzip).

    A truncated last frame is skipped with a warning; other defects raise DumpError.
    """
    path = str(path)
    try:
        fh = _open_binary(path)
    except OSError as err:
        raise DumpError(f"{path}: cannot open dump file: {err.strerror or err}") from None
    try:
        with fh:
            items = _scan_items(fh, path)
    except (OSError, EOFError, gzip.BadGzipFile) as err:
        raise DumpError(f"{path}: cannot read dump file: {err}") from None
    frames: list[FrameIndex] = []
    pending: dict[str, _Item] = {}
    truncated: str | None = None
    for k, item in enumerate(items):
        key = _item_key(item.name)
        is_last = k == len(items) - 1
        if is_last and item.cut:
            truncated = f"item line {item.line} cut short"
            break
        if key not in _HEADER_LINES and key != "ATOMS":
            if is_last and item.newlines == 0:  # the file ends inside this item line
                truncated = f"item line {item.line} cut short"
                break
            raise DumpError(f"{path}:{item.line}: unknown dump item 'ITEM: {item.name}'")
        if key != "ATOMS":
            if key in pending or (key in ("UNITS", "TIME") and "TIMESTEP" in pending):
                raise DumpError(f"{path}:{item.line}: 'ITEM: {item.name}' repeated before ITEM: ATOMS "
                                f"(frame header from line {min(it.line for it in pending.values())})")
            if is_last and (item.newlines + int(item.tail)) < _HEADER_LINES[key] + int(item.tail):
                truncated = f"header at line {item.line}"
                break
            pending[key] = item
            continue
        for need, label in (("TIMESTEP", "TIMESTEP"), ("NATOMS", "NUMBER OF ATOMS"), ("BOX", "BOX BOUNDS")):
            if need not in pending:
                raise DumpError(f"{path}:{item.line}: ITEM: ATOMS without a preceding ITEM: {label}")
        ts_item = pending["TIMESTEP"]
        timestep = _one_number(ts_item, path, int)
        natoms = _one_number(pending["NATOMS"], path, int)
        box = _parse_box(pending["BOX"], path)
        time = _one_number(pending["TIME"], path, float) if "TIME" in pending else None
        columns = tuple(item.name.split()[1:])
        if natoms < 0:
            raise DumpError(f"{path}:{pending['NATOMS'].line + 1}: negative atom count {natoms}")
        if natoms > 0 and not columns:
            raise DumpError(f"{path}:{item.line}: ITEM: ATOMS line names no columns")
        if len(set(columns)) != len(columns):
            raise DumpError(f"{path}:{item.line}: duplicate column names in 'ITEM: {item.name}'")
        nlines = item.newlines
        if is_last and (nlines < natoms or (nlines == natoms and item.tail)):
            truncated = f"timestep {timestep} at line {ts_item.line}: {nlines} of {natoms} atom lines complete"
            break
        if nlines != natoms or item.tail:
            raise DumpError(
                f"{path}:{item.line}: timestep {timestep}: NUMBER OF ATOMS says {natoms} "
                f"but the atom block has {nlines + int(item.tail)} lines"
            )
        frames.append(FrameIndex(
            path=path, ordinal=len(frames), timestep=timestep, natoms=natoms, box=box, columns=columns,
            data_start=item.body_start, data_end=item.body_end, data_line=item.line + 1, time=time,
            offset=ts_item.offset,
        ))
        pending = {}
    else:
        if pending:
            first = min(pending.values(), key=lambda it: it.line)
            truncated = f"header at line {first.line} has no ITEM: ATOMS"
    if truncated is not None:
        warnings.warn(f"{path}: truncated last frame skipped ({truncated})", stacklevel=2)
    return frames


# --------------------------------------------------------------------------- parsing


def _parse_block(raw: bytes, ncol: int, natoms: int, where: str, first_line: int) -> np.ndarray:
    """Parse ``natoms`` whitespace-separated lines of ``ncol`` numbers into (natoms, ncol) float64."""
    if natoms == 0:
        return np.empty((0, ncol), dtype=np.float64)
    if natoms < _SMALL_FRAME:
        # Small blocks: numpy's text parser has far less fixed overhead than pandas (measured).
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                flat = np.fromstring(raw, dtype=np.float64, sep=" ")
            except (ValueError, DeprecationWarning):
                flat = None
        if flat is not None and flat.size == natoms * ncol:
            return flat.reshape(natoms, ncol)
    try:
        # Fast path: single-space separated, optional trailing space (what LAMMPS writes).
        arr = pd.read_csv(io.BytesIO(raw), sep=" ", header=None, engine="c", usecols=range(ncol),
                          dtype=np.float64, na_filter=False).to_numpy()
        if arr.shape == (natoms, ncol):
            return arr
    except (ValueError, pd.errors.ParserError, IndexError):
        pass
    try:
        # Any whitespace (padded formats from dump_modify format).
        df = pd.read_csv(io.BytesIO(raw), sep=r"\s+", header=None, engine="c", dtype=np.float64)
        if df.shape == (natoms, ncol):
            return df.to_numpy()
    except (ValueError, pd.errors.ParserError, IndexError):
        pass
    # Slow path: find the offending line for the error message.
    for k, line in enumerate(raw.decode("ascii", "replace").splitlines()):
        words = line.split()
        if len(words) != ncol:
            raise DumpError(f"{where}:{first_line + k}: expected {ncol} values, got {len(words)}")
        try:
            [float(w) for w in words]
        except ValueError:
            raise DumpError(f"{where}:{first_line + k}: non-numeric value in atom line: {line.strip()[:60]!r}") from None
    raise DumpError(f"{where}:{first_line}: could not parse the atom block")


def _normalise(index: FrameIndex, data: np.ndarray, want: Sequence[str] | None) -> Frame:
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


# --------------------------------------------------------------------------- series


def expand_paths(paths: PathLike | Iterable[PathLike]) -> list[str]:
    """Expand a path, a glob pattern, or a list of either into existing file names."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    out: list[str] = []
    for p in paths:
        p = str(p)
        if os.path.isfile(p):
            out.append(p)
            continue
        hits = sorted(h for h in glob.glob(p) if os.path.isfile(h))
        if not hits:
            raise DumpError(f"{p}: no such dump file (or no file matches the pattern)")
        out.extend(hits)
    if not out:
        raise DumpError("no dump files given")
    return out


class DumpSeries:
    """All frames of one or more dump files, sorted by timestep (stable), read lazily.

    ``len(s)``, ``s[i]`` (a :class:`Frame`), ``s[a:b:c]`` (a new DumpSeries), iteration.
    ``columns``: the columns each Frame keeps (``x``, ``y``, ``z`` mean unscaled
    coordinates whatever the dump's convention); None keeps all.
    """

    def __init__(self, paths: PathLike | Iterable[PathLike], columns: Sequence[str] | None = None,
                 progress: bool = False, *, _index: list[FrameIndex] | None = None) -> None:
        self.columns = tuple(columns) if columns is not None else None
        self.progress = progress
        if _index is not None:
            self._index = _index
        else:
            files = expand_paths(paths)
            index: list[FrameIndex] = []
            for f in files:
                index.extend(index_file(f))
            order = sorted(range(len(index)), key=lambda k: index[k].timestep)
            self._index = [index[k] for k in order]
        self._fh = None
        self._fh_path: str | None = None

    @property
    def index(self) -> list[FrameIndex]:
        """The frame index (one FrameIndex per frame)."""
        return list(self._index)

    @property
    def timesteps(self) -> np.ndarray:
        """Timesteps of all frames."""
        return np.array([f.timestep for f in self._index], dtype=np.int64)

    @property
    def natoms(self) -> np.ndarray:
        """Atom counts of all frames (from the headers; nothing is parsed)."""
        return np.array([f.natoms for f in self._index], dtype=np.int64)

    def __len__(self) -> int:
        return len(self._index)

    def __getitem__(self, key: int | slice) -> "Frame | DumpSeries":
        if isinstance(key, slice):
            return DumpSeries([], self.columns, self.progress, _index=self._index[key])
        n = len(self._index)
        k = key + n if key < 0 else key
        if not 0 <= k < n:
            raise IndexError(f"frame {key} out of range ({n} frames)")
        return self._read(self._index[k])

    def __iter__(self) -> Iterator[Frame]:
        return self.iter()

    def iter(self, start: int | None = None, stop: int | None = None, step: int | None = None) -> Iterator[Frame]:
        """Frames ``start:stop:step``, one at a time (tqdm progress bar if ``progress``)."""
        sel = self._index[slice(start, stop, step)]
        it: Iterable[FrameIndex] = sel
        if self.progress:
            from tqdm import tqdm
            it = tqdm(sel, total=len(sel), unit="frame", desc="reading dump")
        try:
            for fi in it:
                yield self._read(fi)
        finally:
            self.close()

    def _raw(self, fi: FrameIndex) -> bytes:
        if self._fh_path != fi.path:
            self.close()
            self._fh = _open_binary(fi.path)
            self._fh_path = fi.path
        fh = self._fh
        fh.seek(fi.data_start)
        raw = fh.read(fi.data_end - fi.data_start)
        if len(raw) != fi.data_end - fi.data_start:
            raise DumpError(f"{fi.path}:{fi.data_line}: file changed since it was indexed (short read)")
        return raw

    def _read(self, fi: FrameIndex) -> Frame:
        raw = self._raw(fi) if fi.natoms else b""
        data = _parse_block(raw, len(fi.columns), fi.natoms, fi.path, fi.data_line)
        return _normalise(fi, data, self.columns)

    def close(self) -> None:
        """Close the file handle kept open between reads."""
        if self._fh is not None:
            self._fh.close()
        self._fh = None
        self._fh_path = None

    def __enter__(self) -> "DumpSeries":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        files = len({f.path for f in self._index})
        return f"DumpSeries({len(self)} frames from {files} file(s))"


def read_frames(paths: PathLike | Iterable[PathLike], columns: Sequence[str] | None = None,
                start: int | None = None, stop: int | None = None, step: int | None = None,
                progress: bool = False) -> Iterator[Frame]:
    """Iterate frames ``start:stop:step`` (by position after sorting by timestep) of dump file(s)."""
    series = DumpSeries(paths, columns=columns, progress=progress)
    return series.iter(start, stop, step)
