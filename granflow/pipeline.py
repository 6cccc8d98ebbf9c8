"""Scene -> run directory: render (meshes, deck), run the engine, analyse, write the manifest last."""

from __future__ import annotations

import errno
import json
import platform
import shutil
import socket
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from . import __version__, geometry, paths, results, rundir
from .deck import deck_context, render_deck
from .errors import GranflowError
from .earlystop import EarlyStop
from .resume import CannotResume, deck_change, drop_forced_restarts, find_checkpoint, prepare, prune_checkpoints
from .plan import Plan, make_plan
from .engines import EngineRun
from .engines.logwatch import LogFollower
from .stability import StabilityWatch
from .scene import Scene

DECK_NAME = {"liggghts": "in.liggghts", "lammps": "in.lammps"}
#: Engine warnings that are part of normal operation (insertion in rounds) and not shown.
EXPECTED_WARNINGS = ("Less insertions than requested", "Only inserted")


class EngineWarning(UserWarning):
    """A warning the engine printed (timestep checks, lost atoms, ...)."""


LOG_NAME = {"liggghts": "log.liggghts", "lammps": "log.lammps"}


@dataclass
class Rendered:
    directory: Path
    deck: Path
    plan: Plan
    meshes: dict[str, Path]


@dataclass
class RunResult:
    run_dir: Path
    results: dict[str, Any]
    reused: bool
    manifest: dict[str, Any]


def run_dir_for(scene: Scene, out_root: Path) -> Path:
    """Content-addressed run directory of a scene: ``<out_root>/<kind>-<scene_id>``."""
    return Path(out_root) / rundir.run_dir_name(scene.geometry.kind, scene.scene_id())


def render(scene: Scene, dest: Path) -> Rendered:
    """Write scene, plan, meshes and deck into ``dest`` (no engine is run)."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    plan = make_plan(scene)
    scene_data = scene.model_dump(mode="json")
    (dest / "scene.yaml").write_text(yaml.safe_dump(scene_data, sort_keys=False))
    rundir.atomic_write_json(dest / rundir.SCENE_JSON, {"scene_id": scene.scene_id(), "canonical": scene.canonical()})
    rundir.atomic_write_json(dest / "plan.json", plan.as_dict())
    # LAMMPS walls are regions (no STL walls in this release): no meshes to write.
    meshes = (geometry.build_meshes(scene, dest / "meshes", cache=paths.mesh_cache_dir())
              if scene.engine == "liggghts" else {})
    ctx = deck_context(scene, plan, {k: f"meshes/{p.name}" for k, p in meshes.items()})
    deck = dest / DECK_NAME[scene.engine]
    deck.write_text(render_deck(scene, ctx))
    if scene.geometry.kind == "tumbler":
        (dest / "dump").mkdir(exist_ok=True)
    if plan.checkpoint_every:
        (dest / "restart").mkdir(exist_ok=True)
    return Rendered(dest, deck, plan, meshes)


def _engine(scene: Scene):
    if scene.engine == "liggghts":
        from .engines import liggghts

        return liggghts
    from .engines import lammps  # noqa: F401  (issue 4)

    return lammps


def _max_steps(plan: Plan, scene: Scene) -> int:
    base = plan.fill_chunk * plan.fill_max_chunks + plan.settle_chunk * plan.settle_max_chunks
    if scene.geometry.kind == "hopper":
        return base + plan.discharge_chunk * plan.discharge_max_chunks
    return base + plan.spinup_steps + plan.rotate_steps


def check_existing(scene: Scene, run_dir: Path) -> None:
    """Refuse a run directory whose recorded scene is not this scene."""
    sj = run_dir / rundir.SCENE_JSON
    if not sj.exists():
        return
    try:
        recorded = json.loads(sj.read_text())
    except (OSError, json.JSONDecodeError):
        return  # unreadable leftovers of an interrupted render: redone
    if recorded.get("canonical") != scene.canonical():
        raise GranflowError(f"{run_dir}: holds a different scene than {scene.scene_id()} "
                            "(edited by hand?); move it away before running")


def _mark_failed(run_dir: Path, e: BaseException, started: float) -> None:
    """Record why a run failed; no manifest is written, so it never counts as complete.

    On a full disk the record itself may not fit: the missing manifest still says 'not done'.
    """
    drop_forced_restarts(run_dir)
    try:
        rundir.atomic_write_json(run_dir / rundir.FAILED, {
            "status": "failed", "error": str(e) or type(e).__name__, "type": type(e).__name__,
            "exit_status": getattr(e, "exit_status", None), "log_tail": getattr(e, "log_tail", ""),
            "started": started, "ended": time.time()})
    except OSError:
        pass


ENGINE_DONE = "engine.json"


def _same_deck(scene: Scene, run_dir: Path) -> tuple[Plan, dict[str, Path], bool]:
    """(plan, meshes in the run directory, whether its deck computes what this scene's deck
    computes today: the same text, or one that differs only in output, see :func:`deck_change`)."""
    plan, meshes, change = _deck_change(scene, run_dir)
    return plan, meshes, change is None


def _deck_change(scene: Scene, run_dir: Path) -> tuple[Plan, dict[str, Path], str | None]:
    """(plan, meshes in the run directory, None or how its deck differs in what it computes
    from the deck this scene renders today)."""
    plan = make_plan(scene)
    meshes = {p.stem: p for p in (run_dir / "meshes").glob("*.stl")}
    names = {k: f"meshes/{p.name}" for k, p in meshes.items()}
    deck = run_dir / DECK_NAME[scene.engine]
    if not deck.exists():
        return plan, meshes, "it has no deck"
    old, new = deck.read_text(), render_deck(scene, deck_context(scene, plan, names))
    return plan, meshes, None if old == new else deck_change(old, new)


def _record_engine(scene: Scene, run_dir: Path, er: EngineRun, early_stop: Any, started: float) -> None:
    """Record a finished engine run with the checksums of what it wrote, so that a failed
    analysis is redone on the next run without running the engine again."""
    names = [DECK_NAME[scene.engine], LOG_NAME[scene.engine]] + results.output_files(scene, run_dir)
    rundir.atomic_write_json(run_dir / ENGINE_DONE, {
        "exit_status": er.exit_status, "wall_time_s": er.wall_time_s, "version": er.version,
        "command": er.command, "warnings": er.warnings, "steps": er.steps, "early_stop": early_stop,
        "started": started, "ended": time.time(), "checksums": rundir.checksums(run_dir, names)})


def _finished_engine(scene: Scene, run_dir: Path) -> tuple[Rendered, EngineRun, Any, float, dict] | None:
    """The engine run a failed analysis left behind, if its deck is this scene's and every
    file it wrote is intact; else None (the run is redone or resumed as usual). The last item
    says when the engine ended and when this re-analysis began (epoch s)."""
    try:
        rec = json.loads((run_dir / ENGINE_DONE).read_text())
        sums = rundir.checksums(run_dir, list(rec["checksums"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    deck = run_dir / DECK_NAME[scene.engine]
    plan, meshes, same = _same_deck(scene, run_dir)
    if sums != rec["checksums"] or not same:
        return None
    if set(results.output_files(scene, run_dir)) - set(rec["checksums"]):
        return None  # outputs appeared that the engine did not record
    er = EngineRun(exit_status=rec["exit_status"], wall_time_s=rec["wall_time_s"], version=rec["version"],
                   command=rec["command"], log_path=run_dir / LOG_NAME[scene.engine],
                   warnings=rec["warnings"], steps=rec["steps"])
    reanalysed = {"at": time.time(), "engine_ended": rec.get("ended", rec["started"] + rec["wall_time_s"])}
    return Rendered(run_dir, deck, plan, meshes), er, rec["early_stop"], rec["started"], reanalysed


def _resumed(run_dir: Path) -> list[dict]:
    """Where this run has resumed so far (resumed.json; [] for a run never resumed)."""
    p = run_dir / "resumed.json"
    return json.loads(p.read_text()) if p.exists() else []


def _fresh_or_resume(scene: Scene, run_dir: Path) -> tuple[Rendered, list[dict]]:
    """Render a fresh run, or a resume deck when an interrupted run left a usable checkpoint."""
    deck = run_dir / DECK_NAME[scene.engine]
    ck = find_checkpoint(run_dir, LOG_NAME[scene.engine]) if deck.exists() else None
    if ck is not None:
        plan, meshes, change = _deck_change(scene, run_dir)
        names = {k: f"meshes/{p.name}" for k, p in meshes.items()}
        why = f"this granflow renders its deck differently: {change}" if change else None
        if why is None:
            try:
                ctx = prepare(scene, plan, run_dir, ck, LOG_NAME[scene.engine])
            except CannotResume as err:
                why = str(err)
        if why is not None:
            kept = rundir.set_aside(run_dir)
            warnings.warn(f"{run_dir.name}: cannot resume from {ck.file} ({why}); running it again from the start. "
                          f"The interrupted attempt is kept in {kept}", EngineWarning, stacklevel=3)
            ctx = None
        if ctx is not None:
            resume_deck = run_dir / f"in.resume{ck.parts + 1:03d}.{scene.engine}"
            resume_deck.write_text(render_deck(scene, deck_context(scene, plan, names, resume=ctx)))
            previous = _resumed(run_dir)
            previous.append({k: ctx[k] for k in ("file", "step", "phase")} | {"deck": resume_deck.name})
            rundir.atomic_write_json(run_dir / "resumed.json", previous)
            return Rendered(run_dir, resume_deck, plan, meshes), previous
    rundir.clear_incomplete(run_dir)
    r = render(scene, run_dir)
    return r, []


def run_scene(scene: Scene, out_root: Path, *, np: int = 1, progress: bool = True,
              timeout: float | None = None) -> RunResult:
    """Run a scene into its run directory, reusing a complete run of the same scene."""
    # Absolute: the in-process LAMMPS runner changes the working directory while it runs.
    run_dir = run_dir_for(scene, Path(out_root).resolve())
    with rundir.locked(run_dir):
        check_existing(scene, run_dir)
        manifest = rundir.read_manifest(run_dir)  # a corrupt manifest is an error, not a redo
        if manifest is not None:
            problems = rundir.verify(run_dir)
            if problems:
                raise GranflowError(problems[0] + "; move the run directory away to redo it")
            return RunResult(run_dir, rundir.read_results(run_dir), True, manifest)
        finished = _finished_engine(scene, run_dir)
        if finished is not None:
            # the engine finished before and only the analysis failed: analyse again
            rendered, er, early_stop, started, reanalysed = finished
            resumed = _resumed(run_dir)
            (run_dir / rundir.FAILED).unlink(missing_ok=True)
        else:
            rendered, resumed = _fresh_or_resume(scene, run_dir)
            er, early_stop, started, reanalysed = None, None, time.time(), None
        t_mono = time.monotonic()  # spans from here on the monotonic clock: the wall clock can be stepped
        engine = _engine(scene)
        stopper = EarlyStop(scene, rendered.plan, run_dir)
        stability = StabilityWatch(scene, rendered.plan)
        pruned: set[tuple[str, int]] = set()

        def watch(state) -> None:
            if rundir.free_bytes(run_dir) < rundir.MIN_FREE_BYTES:
                raise rundir.disk_full_error(run_dir)
            stability(state)
            stopper(state)
            prune_checkpoints(run_dir, state.restarts, done=pruned)
        try:
            if er is None:
                er = engine.run_deck(rendered.deck, run_dir, np=np, log_name=LOG_NAME[scene.engine],
                                     total_steps=_max_steps(rendered.plan, scene), progress=progress,
                                     timeout=timeout, watch=watch)
                if rundir.free_bytes(run_dir) < rundir.MIN_FREE_BYTES:
                    raise rundir.disk_full_error(run_dir)  # the engine may have lost writes silently
                stability(LogFollower(er.log_path).poll())  # rows printed after the last poll
                stopper.finish()  # checks the engine passed before the watcher saw them
                early_stop = stopper.stopped
                (run_dir / "engine.txt").write_text(er.version + "\n")
                _record_engine(scene, run_dir, er, early_stop, started)
            for w in er.warnings:
                if not any(x in w for x in EXPECTED_WARNINGS):
                    warnings.warn(f"{scene.engine}: {w}", EngineWarning, stacklevel=2)
            t_an = time.monotonic()
            res = results.analyse(scene, rendered.plan, run_dir, early_stop)
            analysis_s = time.monotonic() - t_an
        except OSError as e:
            if e.errno != errno.ENOSPC:
                raise
            err = rundir.disk_full_error(run_dir)
            _mark_failed(run_dir, err, started)
            raise err from None
        except (GranflowError, KeyboardInterrupt) as e:
            _mark_failed(run_dir, e, started)
            raise
        rundir.atomic_write_json(run_dir / rundir.RESULTS, res)
        outputs = results.output_files(scene, run_dir)
        manifest = {
            "status": "complete",
            "scene_id": scene.scene_id(),
            "name": scene.name,
            "kind": scene.geometry.kind,
            "engine": scene.engine,
            "engine_version": er.version,
            "command": er.command,
            "np": np,
            "exit_status": er.exit_status,
            "wall_time_s": er.wall_time_s,
            "analysis_time_s": analysis_s,
            "steps": er.steps,
            "engine_warnings": er.warnings,
            "early_stop": early_stop,
            "resumed_from": resumed,
            "started": started,
            "ended": time.time(),
            # seconds from started to here by the clock the engine's wall time is measured on
            # (this attempt; a re-analysis: the analysis alone)
            "elapsed_s": time.monotonic() - t_mono,
            "reanalysed": reanalysed,
            "granflow_version": __version__,
            "python": sys.version.split()[0],
            "host": socket.gethostname(),
            "platform": platform.platform(),
            "deck_sha256": rundir.sha256_file(run_dir / DECK_NAME[scene.engine]),
            "checksums": rundir.checksums(run_dir, [DECK_NAME[scene.engine], rundir.RESULTS, "scene.yaml",
                                                    rundir.SCENE_JSON] + outputs),
            "results": res,
        }
        rundir.atomic_write_json(run_dir / rundir.MANIFEST, manifest)
        # A complete run needs no checkpoints (they are not results, and ~N x 400 bytes each);
        # removed only after the manifest, so a crash before it still resumes.
        shutil.rmtree(run_dir / "restart", ignore_errors=True)
        return RunResult(run_dir, res, False, manifest)
