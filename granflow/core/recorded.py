"""The runs the committed results files recorded (``validation/results/<study>.json``, one per
study, written by ``granflow report``): each row a run's folder name, scene, results and cost.

A fresh clone has these files but not the run directories they came from; the report rebuilds
a study from them, the cost estimate times a scene by them, and a sweep names (and on request
leaves out) the points they already answer."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator


def rows_of(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """A results file's per-run rows that can stand for a run (results and scene), by run folder name."""
    return {str(r.get("run")): r for r in data.get("runs") or []
            if isinstance(r, dict) and isinstance(r.get("results"), dict) and isinstance(r.get("scene"), dict)}


def read_file(path: Path) -> dict[str, Any] | None:
    """A results file's contents; None where it is missing, unreadable or not a mapping."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def recorded_rows(results_dir: Path) -> Iterator[tuple[Path, str, dict[str, Any]]]:
    """(file, run folder name, row) for every run a results file in ``results_dir`` recorded,
    files in name order; a run several studies share comes once per file."""
    for path in sorted(Path(results_dir).glob("*.json")):
        data = read_file(path)
        for name, row in (rows_of(data) if data is not None else {}).items():
            yield path, name, row


def recorded_runs(results_dir: Path) -> dict[str, Path]:
    """Every run (by folder name, ``<kind>-<scene id>``) recorded in ``results_dir``, and the
    first file (by name) that recorded it."""
    found: dict[str, Path] = {}
    for path, name, _ in recorded_rows(results_dir):
        found.setdefault(name, path)
    return found
