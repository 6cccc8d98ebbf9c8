"""Indexing ``dump custom`` files: one scan finds every frame's header and the byte range of
its atom block (plain or gzip), so that a frame is parsed only when it is asked for.

The scan reads the file in large pieces into one reused buffer (``readinto``: no new memory
per piece, so no page faults and few system calls), finds item lines with ``memchr`` (a
search for the byte ``I``: atom lines hold none) and counts the lines of each atom block
with numpy. A gzip file is inflated with :mod:`zlib` directly (:class:`GzipStream`), in
large pieces, without the per-read copies and checksum pass of :mod:`gzip`.
"""

from __future__ import annotations

import os
import warnings
import zlib
from dataclasses import dataclass

import numpy as np

from granflow.core.errors import DumpError

from .frames import Box, FrameIndex

__all__ = ["index_file", "open_stream", "is_gzip", "GzipStream", "dump_damage"]

_CHUNK = 1 << 22  # bytes read per step while indexing (4 MiB)
_HEADER_CAP = 4096  # bytes kept of a non-ATOMS item's body
_COUNT_STEP = 1 << 20  # newlines are counted with numpy in pieces of this size (cache-sized)
_GZ_IN = 1 << 18  # compressed bytes fed to zlib per step
PathLike = str | os.PathLike


def is_gzip(path: str) -> bool:
    """True if the file starts with the gzip magic bytes."""
    with open(path, "rb") as fh:
        return fh.read(2) == b"\x1f\x8b"


class GzipStream:
    """The decompressed bytes of a gzip file (all members, as :mod:`gzip` reads them), forward only.

    ``readinto``/``read``/``skip`` advance ``pos`` (the offset in the decompressed stream).
    A stream cut short raises EOFError and a damaged one zlib.error, as :mod:`gzip` would.
    """

    def __init__(self, path: str) -> None:
        self._fh = open(path, "rb", buffering=0)
        self._d = zlib.decompressobj(wbits=31)
        self._in = b""  # compressed bytes to feed before reading more of the file
        self._done = False
        self.pos = 0

    def _inflate(self, n: int) -> bytes:
        """Up to ``n`` (> 0) decompressed bytes; b"" at the end of the last member."""
        while not self._done:
            d = self._d
            if d.eof:  # a member ended: another may follow (zero padding between is skipped)
                rest = d.unused_data.lstrip(b"\x00")
                while not rest:
                    more = self._fh.read(_GZ_IN)
                    if not more:
                        self._done = True
                        return b""
                    rest = more.lstrip(b"\x00")
                self._d = zlib.decompressobj(wbits=31)
                self._in = rest
                continue
            if self._in:
                data, self._in = self._in, b""
            elif d.unconsumed_tail:
                data = d.unconsumed_tail
            else:
                data = self._fh.read(_GZ_IN)
            out = d.decompress(data, n)
            if out:
                self.pos += len(out)
                return out
            if not data and not d.eof:
                raise EOFError("Compressed file ended before the end-of-stream marker was reached")
        return b""

    def readinto(self, buf) -> int:
        mv = memoryview(buf)
        out = self._inflate(len(mv))
        mv[:len(out)] = out
        return len(out)

    def read(self, n: int) -> bytes:
        """Exactly ``n`` bytes, fewer only at the end of the stream."""
        parts = []
        while n > 0:
            out = self._inflate(n)
            if not out:
                break
            parts.append(out)
            n -= len(out)
        return parts[0] if len(parts) == 1 else b"".join(parts)

    def skip(self, n: int) -> None:
        while n > 0:
            out = self._inflate(min(n, _CHUNK))
            if not out:
                break
            n -= len(out)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> "GzipStream":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_stream(path: str, *, buffered: bool = False):
    """A stream over the dump's (decompressed) bytes: a :class:`GzipStream` for gzip, else the
    file, unbuffered for ``readinto`` into one's own buffer, or buffered (whole ``read(n)``)."""
    if is_gzip(path):
        return GzipStream(path)
    return open(path, "rb") if buffered else open(path, "rb", buffering=0)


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


class _Counter:
    """Newlines in a range of a buffer: bytearray.count for short ranges, numpy (SIMD) for long."""

    def __init__(self, buf: bytearray) -> None:
        self.buf = buf
        self.arr = np.frombuffer(buf, dtype=np.uint8)
        self.tmp = np.empty(_COUNT_STEP, dtype=bool)

    def count(self, s: int, e: int) -> int:
        if e - s < 4096:
            return self.buf.count(b"\n", s, e)
        arr, tmp, total = self.arr, self.tmp, 0
        for i in range(s, e, _COUNT_STEP):
            j = min(i + _COUNT_STEP, e)
            o = tmp[:j - i]
            np.equal(arr[i:j], 10, out=o)
            total += int(np.count_nonzero(o))
        return total


def _find_item(buf: bytearray, s: int, e: int) -> int:
    """Offset of the first b"\\nITEM:" in buf[s:e], or -1: memchr for 'I', then a check."""
    while True:
        j = buf.find(b"I", s + 1, e)
        if j < 0:
            return -1
        if buf[j - 1] == 10 and buf.startswith(b"ITEM:", j, e):
            return j - 1
        s = j


def _scan_items(fh, path: str) -> list[_Item]:
    """Scan a binary stream (``readinto``) for ``ITEM:`` lines; count the lines of each item's body."""
    items: list[_Item] = []
    base = 0  # absolute offset of buf[0]; buf always starts at a line start
    ln = 1  # line number of buf[0]
    first = True
    cur: _Item | None = None
    buf = bytearray(max(_CHUNK, 16))
    counter = _Counter(buf)
    n = 0  # valid bytes in buf
    eof = False
    while not eof:
        if n == len(buf):  # a line longer than the buffer: grow it
            buf = buf + bytearray(len(buf))
            counter = _Counter(buf)
        got = fh.readinto(memoryview(buf)[n:min(len(buf), n + max(_CHUNK, 1))])
        eof = not got
        n += got or 0
        if first:
            head = bytes(buf[:n]).lstrip()
            if len(head) < 5 and not eof:
                continue
            if head[:5] != b"ITEM:":
                head = bytes(buf[:min(n, 80)]).split(b"\n", 1)[0]
                try:
                    shown = repr(head.decode("ascii"))
                except UnicodeDecodeError:
                    shown = "binary data"
                if not bytes(buf[:n]).strip():
                    shown = "an empty file"
                raise DumpError(f"{path}:1: not a LAMMPS/LIGGGHTS dump file (expected 'ITEM: TIMESTEP', got {shown})")
            first = False
        end = n if eof else buf.rfind(b"\n", 0, n) + 1
        if end == 0 and not eof:  # no complete line yet: read more
            continue
        pos = 0
        while pos < end:
            if pos == 0 and buf.startswith(b"ITEM:", 0, end):
                nxt = 0
            else:
                j = _find_item(buf, max(pos - 1, 0), end)
                nxt = j + 1 if j >= 0 else -1
            seg_end = nxt if nxt >= 0 else end
            if seg_end > pos:
                k = counter.count(pos, seg_end)
                if cur is not None:
                    cur.newlines += k
                    if eof and nxt < 0:
                        last = buf.rfind(b"\n", pos, seg_end) + 1 if k else pos
                        cur.tail = bool(bytes(buf[last:seg_end]).strip())
                    if not cur.name.startswith("ATOMS") and len(cur.body) < _HEADER_CAP:
                        cur.body += bytes(buf[pos:min(seg_end, pos + _HEADER_CAP)])
                ln += k
            if nxt < 0:
                break
            le = buf.find(b"\n", nxt, end)
            le = end if le < 0 else le
            if cur is not None:
                cur.body_end = base + nxt
            name = bytes(buf[nxt + 5:le]).decode("ascii", "replace").strip()
            cur = _Item(name=name, offset=base + nxt, line=ln, body_start=base + min(le + 1, end), cut=le >= end)
            items.append(cur)
            if le < end:
                ln += 1
            pos = le + 1
        base += end
        if end:
            buf[:n - end] = buf[end:n]
            n -= end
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
        fh = open_stream(path)
    except OSError as err:
        raise DumpError(f"{path}: cannot open dump file: {err.strerror or err}") from None
    try:
        with fh:
            items = _scan_items(fh, path)
    except (OSError, EOFError, zlib.error) as err:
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



def dump_damage(path: PathLike) -> str | None:
    """Why a dump file is not whole (cut short, unreadable, no complete frame), or None.
    Not for use beside reading threads: it records warnings (a process-wide setting)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            frames = index_file(path)
    except DumpError as err:
        return str(err)
    if caught:
        return str(caught[0].message)
    if not frames:
        return f"{path}: no complete frame"
    return None
