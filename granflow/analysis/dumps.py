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
  anything else malformed raises :class:`granflow.core.errors.DumpError` naming file and line.
"""

from __future__ import annotations

import glob
import io
import os
from collections import deque
from typing import Iterable, Iterator, Sequence

import numpy as np

from granflow.core.errors import DumpError
from granflow.core.processes import usable_cpus

from .dumpindex import GzipStream, index_file, open_stream
from .frames import Box, Frame, FrameIndex, normalise

__all__ = ["Box", "Frame", "FrameIndex", "DumpSeries", "read_frames", "index_file", "expand_paths"]

_SMALL_FRAME = 1000  # atoms below which numpy parses the block (least fixed cost, measured)
_PLAIN_NUMBER_BYTES = b"0123456789.eE+- \n"  # all a block of finite numbers is made of
PathLike = str | os.PathLike


def _default_workers() -> int:
    """Parsing threads: the cores this process may use, at most 4 (more gain nothing, measured)."""
    return max(1, min(4, usable_cpus()))


def _arrow_pool():
    """The C library's allocator for Arrow's parse buffers: Arrow's own pool keeps what it
    freed, which held 80 MB of RSS over a 200 MB file (measured); malloc gives it back."""
    import pyarrow as pa

    return pa.system_memory_pool()


def _parse_arrow(raw: bytes, ncol: int) -> np.ndarray | None:
    """Single-space separated lines (what LAMMPS and LIGGGHTS write, a trailing space or not)
    parsed by Arrow's CSV reader in C++, without the GIL: None if the block is not of that form."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    eol = raw.find(b"\n")
    trailing = raw[eol - 1:eol] == b" " if eol > 0 else raw.endswith(b" ")
    names = [str(i) for i in range(ncol + trailing)]
    try:
        table = pcsv.read_csv(
            pa.BufferReader(raw),
            read_options=pcsv.ReadOptions(column_names=names, use_threads=False, block_size=max(1 << 20, len(raw) + 1)),
            parse_options=pcsv.ParseOptions(delimiter=" ", quote_char=False, double_quote=False),
            convert_options=pcsv.ConvertOptions(include_columns=names[:ncol], check_utf8=False, null_values=[],
                                                column_types={k: pa.float64() for k in names[:ncol]}),
            memory_pool=_arrow_pool(),
        )
    except (pa.ArrowInvalid, pa.ArrowTypeError, ValueError):
        return None
    out = np.empty((table.num_rows, ncol), dtype=np.float64)
    for k in range(ncol):
        col = table.column(k)
        if col.null_count:
            return None
        row = 0
        for chunk in col.chunks:
            # the chunk's value buffer read in place: pyarrow's to_numpy() imports pandas
            # (half a second, measured) in every process that reads a dump
            n = len(chunk)
            out[row:row + n, k] = np.frombuffer(chunk.buffers()[1], dtype=np.float64, count=n,
                                                offset=chunk.offset * 8)
            row += n
    return out


def _parse_block(raw: bytes, ncol: int, natoms: int, where: str, first_line: int) -> np.ndarray:
    """Parse ``natoms`` whitespace-separated lines of ``ncol`` numbers into (natoms, ncol) float64."""
    if natoms == 0:
        return np.empty((0, ncol), dtype=np.float64)
    if natoms < _SMALL_FRAME and not raw.translate(None, _PLAIN_NUMBER_BYTES):
        # Small blocks of plain numbers: numpy has the least fixed cost (measured). Only then:
        # on other text it warns, and warnings filters cannot be changed from reading threads.
        flat = np.fromstring(raw, dtype=np.float64, sep=" ")
        if flat.size == natoms * ncol:
            return flat.reshape(natoms, ncol)
    arr = _parse_arrow(raw, ncol)
    if arr is not None and arr.shape == (natoms, ncol):
        return arr
    import pandas as pd  # padded formats (dump_modify format) only

    try:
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


def describe_paths(paths: PathLike | Iterable[PathLike]) -> str:
    """Pure: dump path(s) as a message names them: one, two, or the first two and how many more."""
    names = [str(paths)] if isinstance(paths, (str, os.PathLike)) else [str(p) for p in paths]
    if len(names) <= 2:
        return ", ".join(names) or "no dump files"
    return f"{names[0]}, {names[1]} and {len(names) - 2} more"


class DumpSeries:
    """All frames of one or more dump files, sorted by timestep (stable), read lazily.

    ``len(s)``, ``s[i]`` (a :class:`Frame`), ``s[a:b:c]`` (a new DumpSeries), iteration.
    ``columns``: the columns each Frame keeps (``x``, ``y``, ``z`` mean unscaled
    coordinates whatever the dump's convention); None keeps all.
    """

    def __init__(self, paths: PathLike | Iterable[PathLike], columns: Sequence[str] | None = None,
                 progress: bool = False, *, workers: int | None = None,
                 _index: list[FrameIndex] | None = None) -> None:
        self.columns = tuple(columns) if columns is not None else None
        self.progress = progress
        self.workers = workers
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
            return DumpSeries([], self.columns, self.progress, workers=self.workers, _index=self._index[key])
        n = len(self._index)
        k = key + n if key < 0 else key
        if not 0 <= k < n:
            raise IndexError(f"frame {key} out of range ({n} frames)")
        return self._read(self._index[k])

    def __iter__(self) -> Iterator[Frame]:
        return self.iter()

    def iter(self, start: int | None = None, stop: int | None = None, step: int | None = None) -> Iterator[Frame]:
        """Frames ``start:stop:step``, one at a time (tqdm progress bar if ``progress``).

        Frames are parsed ahead on ``workers`` threads (the parsers release the GIL) while this
        thread reads the next blocks; at most ``2 * workers`` frames are held at once.
        """
        sel = self._index[slice(start, stop, step)]
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=len(sel), unit="frame", desc="reading dump")
        workers = self.workers if self.workers is not None else _default_workers()
        try:
            if workers <= 1 or len(sel) < 2:
                for fi in sel:
                    yield self._read(fi)
                    if bar is not None:
                        bar.update()
                return
            from concurrent.futures import Future, ThreadPoolExecutor

            with ThreadPoolExecutor(workers, thread_name_prefix="granflow-dump") as pool:
                pending: deque = deque()
                todo = iter(sel)

                def submit(fi: FrameIndex) -> None:
                    try:
                        raw = self._raw(fi) if fi.natoms else b""
                    except DumpError as err:  # raised in order, when its frame is reached
                        fut: Future = Future()
                        fut.set_exception(err)
                        pending.append(fut)
                        return
                    pending.append(pool.submit(self._parse, fi, raw))

                try:
                    for fi in todo:
                        submit(fi)
                        if len(pending) >= 2 * workers:
                            break
                    while pending:
                        frame = pending.popleft().result()
                        fi = next(todo, None)
                        if fi is not None:
                            submit(fi)
                        yield frame
                        if bar is not None:
                            bar.update()
                finally:
                    for fut in pending:
                        fut.cancel()
        finally:
            if bar is not None:
                bar.close()
            self.close()

    def _raw(self, fi: FrameIndex) -> bytes:
        """The atom block's bytes; a gzip file is read forward (reopened only to go back)."""
        fh = self._fh
        if self._fh_path != fi.path or (isinstance(fh, GzipStream) and fh.pos > fi.data_start):
            self.close()
            fh = self._fh = open_stream(fi.path, buffered=True)
            self._fh_path = fi.path
        size = fi.data_end - fi.data_start
        if isinstance(fh, GzipStream):
            fh.skip(fi.data_start - fh.pos)
            raw = fh.read(size)
        else:
            fh.seek(fi.data_start)
            raw = fh.read(size)
        if len(raw) != size:
            raise DumpError(f"{fi.path}:{fi.data_line}: file changed since it was indexed (short read)")
        return raw

    def _parse(self, fi: FrameIndex, raw: bytes) -> Frame:
        data = _parse_block(raw, len(fi.columns), fi.natoms, fi.path, fi.data_line)
        return normalise(fi, data, self.columns)

    def _read(self, fi: FrameIndex) -> Frame:
        return self._parse(fi, self._raw(fi) if fi.natoms else b"")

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
