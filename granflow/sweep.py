"""Parameter sweeps: a base scene plus grid / zip / points / repeats -> many runs.

A sweep file (YAML)::

    name: friction-study          # optional, default: the file's stem
    base: hopper_base.yaml        # a scene mapping, or a scene file in this file's folder
    grid:                         # cartesian product
      material.friction: [0.3, 0.5]
      geometry.orifice_diameter: [0.02, 0.03]
    zip:                          # paired lists of equal length
      material.restitution: [0.5, 0.9]
      material.density: [2500, 1100]
    points:                       # explicit override mappings
      - {material.rolling_friction: 0.1}
    repeats: 2                    # distinct run.seed values per combination
    slurm: {partition: short, time: "00:30:00", max_concurrent: 4}

Sections combine as grid x zip x points x repeats; an absent section counts as
one empty override. Expansion (``expand``) is pure: dicts in, dicts out. Each
point is then validated as a scene and named by its ``scene_id()``.

On disk, ``<out>/sweeps/<name>-<hash>/`` holds ``sweep.yaml`` (a copy),
``points/NNNN.yaml``, ``points.json`` (index -> scene id -> run dir),
``status/NNNN.{started,done,failed}``, ``logs/`` and the collected
``results.csv`` / ``results.parquet``.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import itertools
import json
import os
import re
import shlex
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from .errors import GranflowError, SceneError
from .physics import seeds_from

SWEEP_KEYS = ("name", "description", "base", "grid", "zip", "points", "repeats", "slurm")
SLURM_KEYS = ("partition", "account", "time", "tasks", "max_concurrent", "job_name", "extra",
              "modules", "python")
#: Options the generated script sets itself; an extra line may not override them.
SLURM_MANAGED = ("array", "output", "error", "job-name", "ntasks", "parsable", "wrap", "chdir", "comment")
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")
_SAFE_WORD = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.,+\-]{0,127}$")
_SLURM_TIME = re.compile(r"^(\d+-\d{1,2}(:\d{1,2}(:\d{1,2})?)?|\d+(:\d{1,2}(:\d{1,2})?)?)$")
_EXTRA_LINE = re.compile(r"^#SBATCH --[A-Za-z][A-Za-z0-9-]*(=[A-Za-z0-9_.,:/@%+=\-]+| [A-Za-z0-9_.,:/@%+=\-]+)?$")
_MODULE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+/\-]{0,127}$")
_PATH = re.compile(r"^/[A-Za-z0-9_.+/\-]{1,4000}$")
_DOTTED = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|\d+))*$")

Status = Literal["done", "failed", "missing", "queued"]


# ---------------------------------------------------------------- spec

@dataclass(frozen=True)
class SlurmOptions:
    """Validated ``slurm:`` section; every value is safe for an ``#SBATCH`` line."""

    partition: str | None = None
    account: str | None = None
    time: str | None = None
    tasks: int | None = None  # MPI ranks per run; default: --np
    max_concurrent: int | None = None  # the array's %M
    job_name: str | None = None
    extra: tuple[str, ...] = ()
    modules: tuple[str, ...] = ()  # 'module load' before the run (names only)
    python: str | None = None  # interpreter on the compute nodes; default: the submitting one


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file: the base scene mapping and the override sections."""

    name: str
    base: dict[str, Any]
    base_dir: Path
    grid: dict[str, list[Any]] = field(default_factory=dict)
    zip: dict[str, list[Any]] = field(default_factory=dict)
    points: list[dict[str, Any]] = field(default_factory=list)
    repeats: int = 1
    slurm: SlurmOptions = SlurmOptions()
    description: str = ""

    def swept_keys(self) -> list[str]:
        """Dotted keys that vary across points, in the order the file gives them."""
        keys: list[str] = [*self.grid, *self.zip]
        for p in self.points:
            keys += [k for k in p if k not in keys]
        if self.repeats > 1 and "run.seed" not in keys:
            keys.append("run.seed")
        return keys


def _mapping(value: Any, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise SceneError(f"{where}: must be a mapping, got {type(value).__name__}")
    return value


def _check_key(key: Any, where: str) -> str:
    if not isinstance(key, str) or not _DOTTED.match(key):
        raise SceneError(f"{where}: {key!r} is not a dotted scene key (like 'material.friction')")
    return key


def parse_slurm(raw: Any, where: str = "slurm") -> SlurmOptions:
    """Validate the ``slurm:`` section strictly: values reach a shell script."""
    data = _mapping(raw, where)
    for k in data:
        if k not in SLURM_KEYS:
            raise SceneError(f"{where}: unknown key '{k}' (allowed: {', '.join(SLURM_KEYS)})")
    out: dict[str, Any] = {}
    for k in ("partition", "account", "job_name"):
        v = data.get(k)
        if v is None:
            continue
        if not isinstance(v, str) or not _SAFE_WORD.match(v):
            raise SceneError(f"{where}.{k}: {v!r} is not allowed (letters, digits, '_', '.', ',', '+', '-' only)")
        out[k] = v
    if data.get("time") is not None:
        t = str(data["time"])
        if not _SLURM_TIME.match(t):
            raise SceneError(f"{where}.time: {t!r} is not a Slurm time limit "
                             "(minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS)")
        out["time"] = t
    for k in ("tasks", "max_concurrent"):
        v = data.get(k)
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise SceneError(f"{where}.{k}: must be a positive integer, got {v!r}")
        out[k] = v
    extra = data.get("extra") or []
    if isinstance(extra, str):
        extra = [extra]
    if not isinstance(extra, list):
        raise SceneError(f"{where}.extra: must be a list of '#SBATCH --option' lines")
    for i, line in enumerate(extra):
        check_extra_line(line, f"{where}.extra[{i}]")
    out["extra"] = tuple(extra)
    modules = data.get("modules") or []
    if isinstance(modules, str):
        modules = [modules]
    if not isinstance(modules, list):
        raise SceneError(f"{where}.modules: must be a list of module names")
    for i, m in enumerate(modules):
        if not isinstance(m, str) or not _MODULE.match(m):
            raise SceneError(f"{where}.modules[{i}]: {m!r} is not a module name "
                             "(letters, digits, '_', '.', '+', '/', '-' only)")
    out["modules"] = tuple(modules)
    py = data.get("python")
    if py is not None:
        if not isinstance(py, str) or not py.startswith("/") or not _PATH.match(py):
            raise SceneError(f"{where}.python: {py!r} must be an absolute path to a python "
                             "(letters, digits, '_', '.', '+', '/', '-' only)")
        out["python"] = py
    return SlurmOptions(**out)


def check_extra_line(line: Any, where: str = "slurm.extra") -> str:
    """An extra line must be ``#SBATCH --opt[=value]`` with no shell metacharacters."""
    if not isinstance(line, str) or not _EXTRA_LINE.match(line):
        raise SceneError(f"{where}: {line!r} refused: an extra line must be '#SBATCH --option[=value]' "
                         "with letters, digits and _ . , : / @ % + = - only")
    opt = line[len("#SBATCH --"):].split("=", 1)[0].split(" ", 1)[0]
    if opt in SLURM_MANAGED:
        raise SceneError(f"{where}: {line!r} refused: granflow sets --{opt} itself")
    return line


def _base_path(base: str, source: Path, where: str) -> Path:
    """The base scene file named by a sweep: relative, and inside the sweep file's folder.

    Sweep files travel between colleagues like scenes, so a path that leaves the folder
    (``../``, an absolute path, a symbolic link pointing elsewhere) is refused.
    """
    folder = source.parent.resolve()
    if not base.strip():
        raise SceneError(f"{where}: base: empty path (give a scene file next to the sweep file, or a scene mapping)")
    if Path(base).is_absolute():
        raise SceneError(f"{where}: base: '{base}' is an absolute path; give a path relative to "
                         f"the sweep file's folder {folder}")
    path = (folder / base).resolve()
    if not path.is_relative_to(folder):
        raise SceneError(f"{where}: base: '{base}' leaves the sweep file's folder {folder}; "
                         "copy the scene next to the sweep file or write it inline as a mapping")
    return path


def parse_sweep(data: dict[str, Any], source: Path) -> SweepSpec:
    """Check a sweep mapping read from ``source``; the base may be a relative path."""
    where = str(source)
    if not isinstance(data, dict):
        raise SceneError(f"{where}: a sweep file must be a YAML mapping")
    for k in data:
        if k not in SWEEP_KEYS:
            raise SceneError(f"{where}: unknown top-level key '{k}' (allowed: {', '.join(SWEEP_KEYS)})")
    if "base" not in data:
        raise SceneError(f"{where}: 'base' is missing (a scene mapping or a path to a scene file)")
    base_dir = source.parent
    base = data["base"]
    if isinstance(base, str):
        from .scene import load_yaml

        path = _base_path(base, source, where)
        base = load_yaml(path)
        base_dir = path.parent
    elif not isinstance(base, dict):
        raise SceneError(f"{where}: base: must be a scene mapping or a path, got {type(base).__name__}")

    grid = _mapping(data.get("grid"), f"{where}: grid")
    for k, v in grid.items():
        _check_key(k, f"{where}: grid")
        if not isinstance(v, list) or not v:
            raise SceneError(f"{where}: grid.{k}: must be a non-empty list of values")
    zipped = _mapping(data.get("zip"), f"{where}: zip")
    lengths = set()
    for k, v in zipped.items():
        _check_key(k, f"{where}: zip")
        if not isinstance(v, list) or not v:
            raise SceneError(f"{where}: zip.{k}: must be a non-empty list of values")
        lengths.add(len(v))
    if len(lengths) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in zipped.items())
        raise SceneError(f"{where}: zip lists must have equal lengths ({sizes})")
    points = data.get("points") or []
    if not isinstance(points, list):
        raise SceneError(f"{where}: points: must be a list of override mappings")
    for i, p in enumerate(points):
        if not isinstance(p, dict):
            raise SceneError(f"{where}: points[{i}]: must be a mapping of dotted keys to values")
        for k in p:
            _check_key(k, f"{where}: points[{i}]")
    both = set(grid) & set(zipped)
    if both:
        raise SceneError(f"{where}: key '{sorted(both)[0]}' is in both grid and zip")
    for i, p in enumerate(points):
        clash = set(p) & (set(grid) | set(zipped))
        if clash:
            raise SceneError(f"{where}: points[{i}]: key '{sorted(clash)[0]}' is also in grid or zip")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 10_000:
        raise SceneError(f"{where}: repeats: must be an integer from 1 to 10000, got {repeats!r}")
    if repeats > 1:  # a swept run.seed is allowed: each value seeds its own repeats
        if isinstance(base.get("run"), dict) and base["run"].get("seeds") is not None:
            raise SceneError(f"{where}: repeats: the base scene fixes run.seeds, so repeats would "
                             "not change the engine's seeds; remove run.seeds")
    name = data.get("name", source.stem)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise SceneError(f"{where}: name: {name!r} must be 1-64 letters, digits, '_', '.', '-'")
    descr = data.get("description", "")
    return SweepSpec(name=name, base=base, base_dir=base_dir, grid=grid, zip=zipped, points=points,
                     repeats=repeats, slurm=parse_slurm(data.get("slurm"), f"{where}: slurm"),
                     description=str(descr))


def load_sweep(path: Path | str) -> SweepSpec:
    """Read and check a sweep file."""
    from .scene import load_yaml

    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such sweep file")
    return parse_sweep(load_yaml(path, "sweep"), path)


# ---------------------------------------------------------------- expansion

def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``a.b.c`` inside nested mappings (numeric parts index lists), creating mappings."""
    parts = key.split(".")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        here = ".".join(parts[: i + 1])
        if isinstance(node, list):
            idx = int(part) if part.isdigit() else None
            if idx is None or idx >= len(node):
                raise SceneError(f"sweep key '{key}': '{here}' is not an index of the list there")
            node = node[idx]
            continue
        if not isinstance(node, dict):
            raise SceneError(f"sweep key '{key}': '{'.'.join(parts[:i])}' is not a mapping")
        if node.get(part) is None:
            node[part] = {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise SceneError(f"sweep key '{key}': '{last}' is not an index of the list there")
        node[int(last)] = copy.deepcopy(value)
    elif isinstance(node, dict):
        node[last] = copy.deepcopy(value)
    else:
        raise SceneError(f"sweep key '{key}': '{'.'.join(parts[:-1])}' is not a mapping")


def get_dotted(data: dict[str, Any], key: str, default: Any = None) -> Any:
    """Read ``a.b.c`` from nested mappings/lists; ``default`` when absent."""
    node: Any = data
    for part in key.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return default
    return node


def combinations(spec: SweepSpec) -> list[dict[str, Any]]:
    """Override mappings (dotted key -> value), one per point, before validation."""
    grid_rows = [dict(zip(spec.grid, vals)) for vals in itertools.product(*spec.grid.values())]
    n_zip = len(next(iter(spec.zip.values()))) if spec.zip else 0
    zip_rows = [{k: v[i] for k, v in spec.zip.items()} for i in range(n_zip)] or [{}]
    point_rows = [dict(p) for p in spec.points] or [{}]
    out = []
    for g, z, p in itertools.product(grid_rows, zip_rows, point_rows):
        combo = {**g, **z, **p}
        if spec.repeats == 1:
            out.append(combo)
            continue
        seed0 = combo.get("run.seed", get_dotted(spec.base, "run.seed", 1))
        if isinstance(seed0, bool) or not isinstance(seed0, int):
            raise SceneError(f"repeats: run.seed must be an integer to derive seeds from, got {seed0!r}")
        for s in seeds_from(seed0, spec.repeats):
            out.append({**combo, "run.seed": s})
    return out


def expand(base: dict[str, Any], overrides: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Pure: one deep copy of ``base`` per override mapping, with the dotted keys set."""
    points = []
    for combo in overrides:
        data = copy.deepcopy(base)
        for k, v in combo.items():
            set_dotted(data, k, v)
        points.append(data)
    return points


# ---------------------------------------------------------------- the sweep on disk

@dataclass
class Point:
    """One validated point of a sweep."""

    index: int
    overrides: dict[str, Any]
    data: dict[str, Any]
    scene_id: str
    run_dir: Path
    scene: Any = None

    @property
    def tag(self) -> str:
        return f"{self.index:04d}"


@dataclass
class Sweep:
    """An expanded, validated sweep with its directory under ``<out>/sweeps``."""

    spec: SweepSpec
    points: list[Point]
    out_root: Path
    source: Path | None = None

    @property
    def sweep_hash(self) -> str:
        blob = json.dumps([p.scene_id for p in self.points]).encode()
        return hashlib.sha256(blob).hexdigest()[:8]

    @property
    def dir(self) -> Path:
        return self.out_root / "sweeps" / f"{self.spec.name}-{self.sweep_hash}"

    def point_file(self, p: Point) -> Path:
        return self.dir / "points" / f"{p.tag}.yaml"

    def status_file(self, p: Point, what: str) -> Path:
        return self.dir / "status" / f"{p.tag}.{what}"

    def status(self, p: Point) -> Status:
        """done iff the run dir is complete; failed iff a run of it failed; else missing."""
        from .rundir import is_complete

        if is_complete(p.run_dir):
            return "done"
        if self.status_file(p, "failed").exists() or self.status_file(p, "done").exists():
            return "failed"  # ran to the end but left no valid manifest, or exited non-zero
        return "missing"

    def statuses(self) -> dict[int, Status]:
        return {p.index: self.status(p) for p in self.points}

    def todo(self) -> list[Point]:
        """Points that are missing or failed, in index order."""
        st = self.statuses()
        return [p for p in self.points if st[p.index] != "done"]

    def clear_status(self, p: Point) -> None:
        for what in ("started", "done", "failed"):
            self.status_file(p, what).unlink(missing_ok=True)

    # -- writing ----------------------------------------------------------
    def write(self) -> None:
        """Write sweep.yaml, points/NNNN.yaml and points.json (idempotent)."""
        for sub in ("points", "status", "logs"):
            (self.dir / sub).mkdir(parents=True, exist_ok=True)
        if self.source is not None:
            atomic_write_text(self.dir / "sweep.yaml", self.source.read_text())
        else:
            atomic_write_text(self.dir / "sweep.yaml", yaml.safe_dump(_spec_dict(self.spec), sort_keys=False))
        for p in self.points:
            atomic_write_text(self.point_file(p), yaml.safe_dump(p.data, sort_keys=False))
        index = {
            "sweep": self.spec.name,
            "hash": self.sweep_hash,
            "swept_keys": self.spec.swept_keys(),
            "points": {p.tag: {"scene_id": p.scene_id, "run_dir": str(p.run_dir),
                               "overrides": p.overrides} for p in self.points},
        }
        atomic_write_text(self.dir / "points.json", json.dumps(index, indent=2, default=str) + "\n")

    # -- collecting -------------------------------------------------------
    def collect(self) -> "Any":
        """One row per complete point: index, scene id, swept keys, results; written atomically."""
        import pandas as pd

        from .rundir import read_results

        rows = []
        keys = self.spec.swept_keys()
        for p in self.points:
            if self.status(p) != "done":
                continue
            try:
                results = flatten(read_results(p.run_dir))
            except (GranflowError, OSError, ValueError) as err:
                print(f"granflow: warning: point {p.tag}: results unreadable, left out of the table ({err})",
                      file=sys.stderr)
                continue
            row: dict[str, Any] = {"point": p.index, "scene_id": p.scene_id}
            for k in keys:
                row.update(flatten({k: get_dotted(p.data, k)}))
            for k, v in results.items():
                row[f"results.{k}" if k in row else k] = v
            row["run_dir"] = str(p.run_dir)
            rows.append(row)
        table = _uniform_columns(pd.DataFrame(rows, columns=None if rows else
                                              ["point", "scene_id", *keys, "run_dir"]))
        atomic_write_bytes(self.dir / "results.csv", table.to_csv(index=False).encode())
        with tempfile.NamedTemporaryFile(dir=self.dir, prefix=".results.", suffix=".parquet",
                                         delete=False) as fh:
            tmp = Path(fh.name)
        try:
            table.to_parquet(tmp, index=False)
            os.replace(tmp, self.dir / "results.parquet")
        finally:
            tmp.unlink(missing_ok=True)
        return table

    def summary(self) -> str:
        st = list(self.statuses().values())
        return (f"sweep {self.spec.name}: {len(st)} points: {st.count('done')} done, "
                f"{st.count('failed')} failed, {st.count('missing')} missing ({self.dir})")


def stale_sweep_dirs(sweep: Sweep) -> list[Path]:
    """Folders of earlier versions of this sweep (same name, another point list) under
    ``<out>/sweeps``; their run directories are shared and are not among them."""
    root = sweep.out_root / "sweeps"
    pat = re.compile(re.escape(sweep.spec.name) + r"-[0-9a-f]{8}")
    out = []
    for d in sorted(root.glob(f"{sweep.spec.name}-*")):
        if d == sweep.dir or not d.is_dir() or d.is_symlink() or not pat.fullmatch(d.name):
            continue
        try:
            if json.loads((d / "points.json").read_text()).get("sweep") != sweep.spec.name:
                continue
        except (OSError, ValueError, AttributeError):
            continue  # not a folder granflow wrote: left alone
        out.append(d)
    return out


def prune(sweep: Sweep, *, dry_run: bool = False) -> list[Path]:
    """Remove (or with ``dry_run`` only list) the folders of earlier versions of this sweep."""
    import shutil

    stale = stale_sweep_dirs(sweep)
    for d in stale:
        if not dry_run:
            shutil.rmtree(d)
        print(f"{'would remove' if dry_run else 'removed'} {d} (an earlier version of this sweep)", flush=True)
    return stale


def _spec_dict(spec: SweepSpec) -> dict[str, Any]:
    return {"name": spec.name, "base": spec.base, "grid": spec.grid, "zip": spec.zip,
            "points": spec.points, "repeats": spec.repeats}


def _uniform_columns(table: "Any") -> "Any":
    """Make each text/mixed column one type (Parquet needs it): mixed values become text."""
    for col in table.columns:
        if table[col].dtype != object:
            continue
        types = {type(v) for v in table[col] if v is not None and v == v}
        if len(types) > 1:
            table[col] = [None if v is None or v != v else str(v) for v in table[col]]
    return table


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings -> {dotted.key: scalar}; lists and other values become JSON text."""
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if data is None or isinstance(data, (bool, int, float, str)):
        return {prefix: data}
    return {prefix: json.dumps(data, default=str)}


def atomic_write_bytes(path: Path, blob: bytes) -> None:
    """Write ``path`` via a temp file in the same folder and ``os.replace``."""
    with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", delete=False) as fh:
        fh.write(blob)
        tmp = Path(fh.name)
    try:
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def build_sweep(spec: SweepSpec, out_root: Path, source: Path | None = None) -> Sweep:
    """Expand, validate each point as a scene and place the sweep under ``out_root``."""
    from .pipeline import run_dir_for
    from .scene import scene_from_dict

    combos = combinations(spec)
    points: list[Point] = []
    seen: dict[str, int] = {}
    for i, (combo, data) in enumerate(zip(combos, expand(spec.base, combos))):
        label = ", ".join(f"{k}={v!r}" for k, v in combo.items()) or "base"
        try:
            scene = scene_from_dict(data, spec.base_dir, source=f"sweep point {i} ({label})")
        except SceneError:
            raise
        except GranflowError as err:
            raise SceneError(f"sweep point {i} ({label}): {err}") from None
        sid = scene.scene_id()
        if sid in seen:
            raise SceneError(f"sweep points {seen[sid]} and {i} ({label}) are the same scene "
                             f"(id {sid}); remove the duplicate value")
        seen[sid] = i
        points.append(Point(index=i, overrides=combo, data=data, scene_id=sid,
                            run_dir=Path(run_dir_for(scene, out_root)), scene=scene))
    if not points:
        raise SceneError("the sweep has no points")
    return Sweep(spec=spec, points=points, out_root=Path(out_root), source=source)


# ---------------------------------------------------------------- CLI

HELP_EPILOG = """\
sweep file:
  base: hopper_base.yaml          # scene mapping, or a scene file in the sweep file's folder
  grid: {material.friction: [0.3, 0.5], geometry.orifice_diameter: [0.01, 0.012]}
  zip: {material.restitution: [0.4, 0.9], material.density: [2500, 1100]}
  points: [{particles.diameter: 0.003}]
  repeats: 2                      # distinct run.seed values per combination
  slurm: {partition: short, account: proj, time: "01:00:00", tasks: 4,
          max_concurrent: 8, extra: ["#SBATCH --mem=4G"]}

examples:
  granflow sweep inputs/sweeps/example.yaml --jobs 2
  granflow sweep inputs/sweeps/example.yaml --executor slurm --dry-run
"""


def register(subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to the main CLI."""
    p = subparsers.add_parser(
        "sweep", help="run a parameter sweep (grid / zip / points / repeats) locally or on Slurm",
        description="Expand SWEEP.yaml into point scenes under OUT/sweeps/<name>-<hash>/, run the "
                    "points that are missing or failed, and collect every complete point into "
                    "results.csv and results.parquet. Re-running skips finished points.",
        epilog=HELP_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep_file", metavar="SWEEP.yaml", type=Path, help="the sweep file")
    p.add_argument("--executor", choices=("local", "slurm"), default="local",
                   help="local (default): a bounded pool of 'granflow run' processes; slurm: one job array")
    p.add_argument("--jobs", type=int, default=None,
                   help="local: runs side by side (default: cores // np)")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per run (default 1; slurm: unless slurm.tasks is set)")
    p.add_argument("--out", type=Path, default=Path("runs"), help="output root holding run dirs and sweeps/ (default: runs)")
    p.add_argument("--dry-run", action="store_true",
                   help="write the point scenes (and for slurm the job script) but run nothing")
    p.add_argument("--no-follow", action="store_true",
                   help="slurm: submit and return; re-run the command later to collect")
    p.add_argument("--poll", type=float, default=5.0, help="slurm: seconds between squeue polls (default 5)")
    p.add_argument("--prune", action="store_true",
                   help="remove the sweeps/<name>-<hash>/ folders that earlier versions of this sweep file "
                        "left (point lists, status, logs, tables; the shared run directories stay); "
                        "with --dry-run, only list them")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    """``granflow sweep``: expand, run what is missing, collect; 0 iff every point is done."""
    from . import executors

    if args.np < 1:
        raise SceneError(f"--np must be at least 1, got {args.np}")
    if args.jobs is not None and args.jobs < 1:
        raise SceneError(f"--jobs must be at least 1, got {args.jobs}")
    spec = load_sweep(args.sweep_file)
    sweep = build_sweep(spec, Path(args.out), source=Path(args.sweep_file))
    sweep.write()
    if args.prune:
        prune(sweep, dry_run=args.dry_run)
    todo = sweep.todo()
    print(f"sweep {spec.name}: {len(sweep.points)} points, {len(todo)} to run -> {sweep.dir}", flush=True)
    if args.executor == "local":
        if args.dry_run:
            for p in todo:
                print("  " + shlex.join(executors.run_command(sweep.point_file(p), sweep.out_root, args.np)))
            return 0
        jobs = args.jobs or max(1, executors.cpu_count() // args.np)
        interrupted = executors.run_local(sweep, todo, jobs=jobs, np=args.np)
        table = sweep.collect()
        print(f"{sweep.summary()}; table: {len(table)} rows", flush=True)
        if interrupted:
            return 130
    else:
        res = executors.run_slurm(sweep, todo, np=args.np, dry_run=args.dry_run,
                                  follow=not args.no_follow, poll_s=args.poll)
        if args.dry_run:
            return 0
        if not res.followed and args.no_follow:
            print("jobs are queued; re-run this command to follow them and collect the table", flush=True)
            return 0
        table = sweep.collect()
        print(f"{sweep.summary()}; table: {len(table)} rows", flush=True)
        if not res.followed:
            return 130
    return 0 if all(s == "done" for s in sweep.statuses().values()) else 1
