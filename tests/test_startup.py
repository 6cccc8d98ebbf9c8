"""granflow's own time at start-up: what a scene's loading imports, the imports made while the
engine runs, the compiled-template cache (issue 23)."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from granflow import kinds
from granflow.core.preload import preload
from granflow.run.pipeline import PRELOAD

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "scenes"


def _loaded_after(code: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.splitlines()[-1])


@pytest.mark.parametrize("kind", ["hopper", "tumbler", "pile"])
def test_loading_and_rendering_a_scene_imports_no_analysis(kind: str, tmp_path: Path) -> None:
    """Up to the engine's start, granflow needs the scene and the deck: the analysis and what it
    imports (Arrow, pandas, matplotlib, meshio on a mesh-cache hit) load later, or while the engine runs."""
    code = (f"from granflow.scene.loading import load_scene\nfrom granflow.run import pipeline\n"
            f"s = load_scene({str(TINY / f'tiny_{kind}.yaml')!r})\n"
            f"pipeline.render(s, __import__('pathlib').Path({str(tmp_path / 'run')!r}))")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)  # fills the mesh cache
    loaded = _loaded_after(code.replace("'run'", "'run2'").replace(str(tmp_path / "run"), str(tmp_path / "run2")))
    heavy = [m for m in loaded if m.startswith("granflow.analysis") or m.split(".")[0] in
             ("pyarrow", "pandas", "matplotlib", "meshio", "scipy")]
    assert heavy == []


@pytest.mark.parametrize("name", sorted(kinds.KINDS))
def test_preloaded_modules_exist(name: str) -> None:
    """A misspelt module in a kind's ``analysis_modules`` would preload nothing, silently."""
    mods = kinds.KINDS[name].analysis_modules + PRELOAD
    assert kinds.KINDS[name].analysis_modules, f"{name} lists no analysis modules"
    for m in mods:
        importlib.import_module(m)


def test_preload_imports_on_a_thread_and_leaves_failures_to_the_real_import() -> None:
    loaded = _loaded_after("from granflow.core.preload import preload\n"
                           "preload(['no_such_module_xyz', 'json']).join()\n"
                           "preload(['granflow.analysis.heap']).join()")
    assert "granflow.analysis.heap" in loaded
    t = preload(["no_such_module_xyz"])
    t.join(5)
    assert not t.is_alive()
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("no_such_module_xyz")


def _render(tmp_path: Path, cache: Path) -> str:
    """The tiny drum's deck, rendered in a fresh process with ``cache`` as XDG_CACHE_HOME."""
    dest = tmp_path / f"deck{len(list(tmp_path.glob('deck*')))}"
    code = (f"from pathlib import Path\nfrom granflow.scene.loading import load_scene\nfrom granflow.run import pipeline\n"
            f"r = pipeline.render(load_scene({str(TINY / 'tiny_tumbler.yaml')!r}), Path({str(dest)!r}))\n"
            f"print(r.deck.read_text(), end='')")
    env = dict(os.environ, XDG_CACHE_HOME=str(cache))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT,
                          env=env).stdout


def test_compiled_templates_are_kept_and_give_the_same_deck(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    first = _render(tmp_path, cache)
    kept = list((cache / "granflow" / "templates").iterdir())
    assert kept, "no compiled template was kept"
    assert _render(tmp_path, cache) == first


def test_a_cache_that_cannot_be_written_is_skipped(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")  # XDG_CACHE_HOME is a file: the cache folder cannot be made
    assert _render(tmp_path, blocked) == _render(tmp_path, tmp_path / "ok")
