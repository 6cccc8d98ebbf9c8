"""A blind prediction: a calibration file's ``predict`` sweeps run with the calibrated values
set in their base scene (under the parameters' keys, or the keys an entry's ``set`` maps to
them), named ``<sweep>-calibrated-<calibration>``, nothing else changed."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any, Callable, Sequence

from granflow.core.recorded import recorded_runs
from granflow.scene.dotted import set_dotted
from granflow.sweep.spec import load_sweep
from granflow.sweep.store import build_sweep

from .spec import Calibration


def predict(cal: Calibration, x: Sequence[float], out_root: Path, runner: Callable[[Any, list[Any]], bool],
            skip_recorded: Path | None = None) -> list[Path]:
    """Run each ``predict`` sweep of ``cal`` with its parameters at ``x``; the sweep folders.
    With ``skip_recorded`` (a results folder), points whose run a results file there recorded
    are not run again."""
    out = []
    done = recorded_runs(skip_recorded) if skip_recorded is not None else {}
    for pred in cal.predict:
        spec = load_sweep(pred.path)
        base = copy.deepcopy(spec.base)
        value = {p.key: float(v) for p, v in zip(cal.parameters, x)}
        keys = pred.keys or tuple((k, k) for k in value)
        for scene_key, param in keys:
            set_dotted(base, scene_key, value[param])
        said = ", ".join(f"{k} = {value[p]:.4g}" + ("" if k == p else f" (the calibrated {p})") for k, p in keys)
        spec = dataclasses.replace(spec, base=base, name=f"{spec.name}-calibrated-{cal.name}",
                                   description=f"{spec.description} (calibrated by {cal.name}: {said})")
        sweep = build_sweep(spec, out_root)
        sweep.write()
        todo = [p for p in sweep.todo() if p.run_dir.name not in done]
        if todo and runner(sweep, todo):
            raise KeyboardInterrupt
        sweep.collect()
        out.append(sweep.dir)
    return out
