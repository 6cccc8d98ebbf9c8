"""What the benchmarks share: running a scene mapping into a row (answer, cost, throughput,
granflow's own time), reading engine Loop lines, and finding finished runs.

Benchmarks are run from the checkout's root as modules (``python -m benchmarks.tradeoff``);
they import granflow and this module, never each other's internals or the tests.
"""

from __future__ import annotations

import json
import math
import statistics
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, Iterator

from granflow.analysis.flowrate import flowrate_from_massflow
from granflow.core.errors import GranflowError
from granflow.engines import ENGINES
from granflow.engines.logwatch import LogFollower
from granflow.kinds.hopper import MASSFLOW
from granflow.run import rundir
from granflow.run.pipeline import render, run_dir_for, run_scene
from granflow.run.resume import earlier_attempts_s
from granflow.scene.loading import scene_from_dict

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
HOPPER_WINDOW = (0.25, 1.1)  # s of discharge common to every hopper point of the trade-off benchmark


def fmt(x: Any, spec: str) -> str:
    """A number for a results table ('' for a missing or non-finite one)."""
    return "" if x in ("", None) or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


#: The reason in the row of a point that --report-only found unfinished.
NOT_FINISHED = "not finished yet (--report-only starts nothing)"
MEASURING = ("discharge", "rotate", "measure")  # deck phases whose bed is dense and flowing


def loop_lines(run_dir: Path) -> Iterator[tuple[float, int, int, int, str]]:
    """(seconds, procs, steps, atoms, phase) of every engine "Loop time" line in a run's logs
    (a resumed run's earlier attempts' too)."""
    for log in sorted(run_dir.glob("log.*")):
        yield from loop_lines_of(log)


def loop_lines_of(log: Path) -> Iterator[tuple[float, int, int, int, str]]:
    """(seconds, procs, steps, atoms, phase) of every "Loop time" line of one engine log."""
    yield from LogFollower(log).poll().loops


def loop_stats(run_dir: Path) -> tuple[float, float, int]:
    """(engine loop seconds, particle-steps, procs) summed over every run command's Loop line."""
    secs = psteps = 0.0
    procs = 1
    for sec, procs, steps, atoms, _ in loop_lines(run_dir):
        secs += sec
        psteps += steps * atoms
    return secs, psteps, procs


def engine_span_by_files(run_dir: Path, engine: str) -> float | None:
    """Wall-clock seconds from the last attempt's deck being written to its log's last write,
    from the files' times: the engine's span on the same clock as a manifest's started/ended
    (its exit after the last log line, some 0.1 s, then counts as granflow's)."""
    spec = ENGINES[engine]
    decks = sorted(run_dir.glob(f"in.resume*.{engine}")) or [run_dir / spec.deck_name]
    log = run_dir / spec.log_name
    try:
        return log.stat().st_mtime - decks[-1].stat().st_mtime
    except OSError:
        return None


def overhead(scene: Any, manifest: dict[str, Any], loop_s: float, earlier_s: float = 0.0,
             run_dir: Path | None = None) -> dict[str, float]:
    """granflow's own seconds around the engine's loop, in parts.

    render: deck, meshes and plan, timed again here into a scratch folder; around: following
    the log, the stability and early-stop checks, the analysis and the manifest (the
    manifest's span minus the engine's, both on one clock); engine_setup: the engine's time outside
    its loops (start-up, mesh reading, the set-up of each chunked run command), from the
    engine time of every attempt (``earlier_s`` [s]: the loops of those before the last).
    """
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.monotonic()
        render(scene, Path(tmp) / "r")
        render_s = time.monotonic() - t0
    re = manifest.get("reanalysed")
    if re:  # engine and analysis ran at different times: count the two spans around them
        around = (re["engine_ended"] - manifest["started"] - manifest["wall_time_s"]
                  + manifest["ended"] - re["at"])
    elif manifest.get("elapsed_s") is not None:  # one clock for both spans
        around = manifest["elapsed_s"] - manifest["wall_time_s"]
    else:  # older manifests: both spans on the wall clock, the engine's from its files' times
        span = engine_span_by_files(run_dir, scene.engine) if run_dir is not None else None
        around = manifest["ended"] - manifest["started"] - (manifest["wall_time_s"] if span is None else span)
    around = max(0.0, around)
    own = render_s + around
    return {"render_s": render_s, "around_s": around, "granflow_s": own,
            "granflow_fraction": own / loop_s if loop_s else float("nan"),
            "engine_setup_s": max(0.0, manifest["wall_time_s"] + earlier_s - loop_s)}


def engine_finished(run_dir: Path) -> bool:
    """Whether a failed single-rank LIGGGHTS run's engine finished its deck: its engine.json
    says so (exit status 0); runs older than engine.json by the log's closing GRANFLOW DONE."""
    try:
        rec = json.loads((run_dir / rundir.ENGINE_DONE).read_text())
    except (OSError, ValueError):
        log = run_dir / ENGINES["liggghts"].log_name
        return log.exists() and "GRANFLOW DONE" in log.read_text(errors="replace")
    return rec.get("exit_status") == 0 and "liggghts" in str(rec.get("version", "")).lower()


def throughput_by_size(roots: list[Path]) -> list[dict[str, Any]]:
    """Particle-steps per second against particle count, from every single-rank LIGGGHTS run
    under ``roots`` whose engine finished: each run command's Loop line in a measuring phase
    (discharge, rotation) is one sample (hopper discharges sweep the count down as particles leave). Median per
    logarithmic bin of the count."""
    samples: list[tuple[int, float, str]] = []
    runs: list[tuple[Path, str]] = []
    for root in roots:
        for man in Path(root).rglob(rundir.MANIFEST):
            try:
                m = json.loads(man.read_text())
            except (OSError, ValueError):
                continue
            if m.get("status") == "complete" and m.get("np") == 1 and m.get("engine") == "liggghts":
                runs.append((man.parent, m.get("kind", "")))
        # the engine's speed does not depend on the analysis: a run whose engine finished
        # its deck counts even if its numbers could not be measured (a short probe)
        for failed in Path(root).rglob(rundir.FAILED):
            if engine_finished(failed.parent):
                runs.append((failed.parent, failed.parent.name.split("-")[0]))
    for run_dir, kind in runs:
        for sec, procs, steps, atoms, phase in loop_lines(run_dir):
            # only the measuring phases: a dense, flowing bed (insertion and settling, with
            # few contacts while the bed falls, run up to twice as fast per particle)
            if phase in MEASURING and procs == 1 and steps >= 200 and sec > 0.2:
                samples.append((atoms, steps * atoms / sec, kind))
    bins: dict[int, list[tuple[int, float, str]]] = {}
    for s_ in samples:
        bins.setdefault(round(4 * math.log10(s_[0])), []).append(s_)
    out = []
    for b in sorted(bins):
        v = bins[b]
        out.append({"n_particles": int(statistics.median(x[0] for x in v)),
                    "psteps_per_s": statistics.median(x[1] for x in v),
                    "q25": statistics.quantiles([x[1] for x in v], n=4)[0] if len(v) > 1 else v[0][1],
                    "q75": statistics.quantiles([x[1] for x in v], n=4)[2] if len(v) > 1 else v[0][1],
                    "samples": len(v), "kinds": " ".join(sorted({x[2] for x in v}))})
    return out


def run_data(kind: str, data: dict[str, Any], np: int, out: Path, label: str, *, window: bool,
             report_only: bool = False) -> dict[str, Any]:
    """Run (or reuse) one scene mapping; a failed run gives a row without an answer. With
    ``report_only`` a run that is not complete is not started: its row says so."""
    unit = "g/s" if kind == "hopper" else "deg"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # timestep warnings above 20 %: the point of the benchmark
        scene = scene_from_dict(data, source=label)
        try:
            if report_only and not rundir.is_complete(run_dir_for(scene, out / f"np{np}")):
                raise GranflowError(NOT_FINISHED)
            r = run_scene(scene, out / f"np{np}", np=np, progress=False)
        except GranflowError as e:
            return {"value": None, "stderr": None, "unit": unit, "failed": str(e).splitlines()[0][:200],
                    "cost_s": float("nan"), "psteps_per_s": float("nan"), "engine_wall_s": float("nan")}
    m = r.manifest
    loop_s, psteps, _ = loop_stats(r.run_dir)
    earlier = earlier_attempts_s(r.run_dir, ENGINES[scene.engine].log_name)[0]  # a resumed run: every attempt's
    row: dict[str, Any] = {"n_particles": m["results"].get("n_particles", ""),
                           "engine_wall_s": m["wall_time_s"] + earlier, "loop_s": loop_s,
                           "psteps_per_s": psteps / loop_s if loop_s else float("nan"), "psteps": psteps,
                           "attempts": 1 + len(m.get("resumed_from") or []),
                           "reused": r.reused, "run_dir": str(r.run_dir), "unit": unit, "failed": ""}
    row.update(overhead(scene, m, loop_s, earlier, r.run_dir))
    row["cost_s"] = row["engine_wall_s"] * np  # core-seconds
    if kind == "hopper" and window:
        w = flowrate_from_massflow(r.run_dir / MASSFLOW, window=HOPPER_WINDOW)
        row.update(value=w.mass_rate_kg_s * 1e3, stderr=w.mass_rate_stderr_kg_s * 1e3)
    elif kind == "hopper":
        row.update(value=r.results["mass_rate_kg_s"] * 1e3, stderr=r.results["mass_rate_stderr_kg_s"] * 1e3)
    else:
        row.update(value=r.results.get("angle_deg"), stderr=r.results.get("angle_stderr_deg"),
                   regime=r.results.get("regime"))
    row["early_stop"] = (m.get("early_stop") or {}).get("reason", "")
    return row


def full_length_runs(out: Path, name: str) -> Iterator[Path]:
    """Run directories under ``out`` of the scene ``name`` that ran to their full length
    (complete, not stopped early)."""
    for man in sorted(Path(out).rglob(rundir.MANIFEST)):
        try:
            m = json.loads(man.read_text())
        except (OSError, ValueError):
            continue
        if m.get("name") == name and not m.get("early_stop"):
            yield man.parent




def drum_run(run: Path) -> tuple[dict[str, Any], float, list[Any]]:
    """A complete drum run's scene (as written), its grains' mean diameter [m] and its dump
    frames in order; SystemExit with a one-line reason for anything else."""
    import yaml

    from granflow.analysis.dumps import DumpSeries

    if not rundir.is_complete(run):
        raise SystemExit(f"{run}: not a complete run")
    scene = yaml.safe_load((run / "scene.yaml").read_text())
    if scene["geometry"].get("kind") != "tumbler":
        raise SystemExit(f"{run}: not a drum")
    parts = scene["particles"]
    d = (parts.get("normal") or {}).get("mean") or parts["diameter"]
    return scene, float(d), list(DumpSeries(sorted((run / "dump").glob("*.dump"))))


def csv_text(fields: list[str], rows: list[dict[str, Any]], lineterminator: str = "\r\n") -> str:
    """``rows`` under the header ``fields`` as CSV text (a missing field is left empty)."""
    import csv
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, restval="", lineterminator=lineterminator)
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_file(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (its folder made if missing)."""
    from granflow.core.files import atomic_write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


def write_csv(path: Path, fields: list[str], rows: list[dict[str, Any]], lineterminator: str = "\r\n") -> None:
    """``rows`` under ``fields`` to the CSV file ``path``, whole or not at all."""
    write_file(path, csv_text(fields, rows, lineterminator))


def write_results(stem: str, fields: list[str], rows: list[dict[str, Any]], text: str) -> None:
    """benchmarks/results/<stem>.csv (``rows`` under ``fields``) and <stem>.md (``text``), each
    written whole or not at all, and ``text`` printed."""
    write_csv(RESULTS / f"{stem}.csv", fields, rows)
    write_file(RESULTS / f"{stem}.md", text)
    print(text)
