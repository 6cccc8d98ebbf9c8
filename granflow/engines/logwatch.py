"""Follow a LIGGGHTS/LAMMPS log while the engine writes it: thermo rows, phases, errors, warnings."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps with (\d+) atoms")


class Loop(NamedTuple):
    """One finished ``run`` command, from the engine's "Loop time" line."""

    seconds: float  # the loop's wall time [s]
    procs: int
    steps: int  # the steps it ran (the thermo rows' span where the engine stopped it early)
    atoms: int
    phase: str  # the granflow phase it ran in ("" before the first)


@dataclass
class LogState:
    """What has been read of a log so far."""

    step: int = 0
    phase: str = ""
    columns: list[str] = field(default_factory=list)
    last_row: dict[str, float] = field(default_factory=dict)
    #: every thermo row so far, with the phase it was printed in
    rows: list[tuple[str, dict[str, float]]] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    fail: list[str] = field(default_factory=list)
    done: bool = False
    version: str = ""
    restarts: list[tuple[str, int, list[str]]] = field(default_factory=list)  # (label, step, extra)
    marks: dict[str, str] = field(default_factory=dict)
    loops: list[Loop] = field(default_factory=list)


class LogFollower:
    """Incrementally parse a growing log file (reads only new complete lines)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.offset = 0
        self.state = LogState()
        self._partial = b""
        self._warning: str | None = None  # a multi-line warning being read
        self._seen: dict[str, tuple[int, str, int]] = {}  # warning's shape -> (index, first text, count)
        self._run_start: int | None = None  # the step of the running command's first thermo row

    def poll(self) -> LogState:
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self.offset)
                chunk = fh.read()
        except FileNotFoundError:
            return self.state
        self.offset += len(chunk)
        data = self._partial + chunk
        lines = data.split(b"\n")
        self._partial = lines.pop()
        for raw in lines:
            self._line(raw.decode("utf-8", "replace").rstrip())
        return self.state

    def _line(self, line: str) -> None:
        s = self.state
        if not line:
            return
        if self._warning is not None:
            # LIGGGHTS prints some warnings as a bare "WARNING:" and the text on tab-indented lines
            if line.startswith("\t"):
                self._warning += " " + line.strip()
                return
            self._add_warning(self._warning)
            self._warning = None
        if line.startswith(("LIGGGHTS (Version", "LAMMPS (")) and not s.version:
            s.version = line.strip()
            return
        if line.startswith("ERROR"):
            s.errors.append(line.strip())
            return
        if line.startswith("WARNING"):
            if line.strip().rstrip(":") == "WARNING":
                self._warning = "WARNING:"
            else:
                self._add_warning(line.strip())
            return
        if line.startswith("GRANFLOW PHASE "):
            s.phase = line.split(None, 2)[2]
            return
        if line.startswith("GRANFLOW-FAIL"):
            s.fail.append(line[len("GRANFLOW-FAIL"):].strip())
            return
        if line.startswith("GRANFLOW RESTART "):
            parts = line.split()
            if len(parts) >= 4 and parts[3].isdigit():
                s.restarts.append((parts[2], int(parts[3]), parts[4:]))
            return
        if line.startswith("GRANFLOW MARK "):
            parts = line.split()
            if len(parts) >= 4:
                s.marks.setdefault(parts[2], parts[3])
            return
        if line.startswith("GRANFLOW DONE"):
            s.done = True
            return
        tok = line.split()
        if tok[0] == "Step":
            s.columns = _dedupe(tok)
            self._run_start = None
            return
        if s.columns and len(tok) == len(s.columns) and _is_int(tok[0]):
            try:
                s.last_row = {c: float(v) for c, v in zip(s.columns, tok)}
            except ValueError:
                return
            s.rows.append((s.phase, s.last_row))
            s.step = int(tok[0])
            if self._run_start is None:
                self._run_start = s.step
        elif line.startswith("Loop time"):
            s.columns = []
            if m := _LOOP.match(line):
                steps = int(m.group(3))
                if self._run_start is not None and 0 < s.step - self._run_start < steps:
                    steps = s.step - self._run_start  # stopped early: the engine prints the planned count
                s.loops.append(Loop(float(m.group(1)), int(m.group(2)), steps,
                                    int(m.group(4)), s.phase.split()[0] if s.phase else ""))
            self._run_start = None

    def _add_warning(self, text: str) -> None:
        """Keep a warning once: one that repeats with other numbers (LIGGGHTS' timestep checks
        print one per thermo row) is kept as its first text with the count of the others."""
        shape = _NUMBER.sub("#", text)
        if shape not in self._seen:
            self._seen[shape] = (len(self.state.warnings), text, 1)
            self.state.warnings.append(text)
            return
        idx, first, n = self._seen[shape]
        if text == first:
            return
        self._seen[shape] = (idx, first, n + 1)
        self.state.warnings[idx] = f"{first} (and {n} more like it)"


_NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def _dedupe(names: list[str]) -> list[str]:
    """Repeated header names (LIGGGHTS prints 'ts_check' for f_ts_check[1..3]) become name[k]."""
    counts = {n: names.count(n) for n in names}
    seen: dict[str, int] = {}
    out = []
    for n in names:
        if counts[n] > 1:
            seen[n] = seen.get(n, 0) + 1
            out.append(f"{n}[{seen[n]}]")
        else:
            out.append(n)
    return out


def _is_int(t: str) -> bool:
    return t.isdigit()


def nonfinite(row: dict[str, float]) -> list[str]:
    """Thermo columns holding NaN or infinity."""
    return [k for k, v in row.items() if not math.isfinite(v)]
