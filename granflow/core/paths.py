"""Where granflow's data lives: its templates, reference data and profiles, and the mesh cache.

In an installed wheel the data ship inside the package (``granflow/templates``,
``granflow/reference``, ``granflow/profiles``: pyproject.toml maps the checkout's
``templates/``, ``validation/`` and ``inputs/profiles/`` there). In a checkout (an editable
install, or ``GRANFLOW_HOME`` pointing at one) they are read where they are kept.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import GranflowError

PACKAGE = Path(__file__).resolve().parent.parent  # granflow/
#: data folder -> (its name inside the installed package, its place in a checkout)
DATA = {
    "templates": ("templates", "templates"),
    "reference": ("reference", "validation"),
    "profiles": ("profiles", "inputs/profiles"),
}


def checkout_root() -> Path | None:
    """The checkout granflow runs from (GRANFLOW_HOME, or the folder holding the package when
    it holds ``templates/`` too); None for an installed wheel."""
    env = os.environ.get("GRANFLOW_HOME")
    if env:
        return Path(env)
    root = PACKAGE.parent
    return root if (root / "templates").is_dir() and (root / "pyproject.toml").is_file() else None


def data_dir(name: str) -> Path:
    """The folder holding granflow's ``name`` data (see :data:`DATA`)."""
    packaged, in_checkout = DATA[name]
    root = checkout_root()
    where = root / in_checkout if root is not None else PACKAGE / packaged
    if not where.is_dir():
        raise GranflowError(f"cannot find granflow's {name} data (looked in {where}); reinstall granflow "
                            "(pip install granflow's checkout) or set GRANFLOW_HOME to its checkout")
    return where


def templates_dir() -> Path:
    """Jinja2 templates of the decks, the report and the Slurm script."""
    return data_dir("templates")


def reference_dir() -> Path:
    """Reference data of the validation studies (beverloo.yaml, drum_sunday2020.*)."""
    return data_dir("reference")


def results_dir() -> Path | None:
    """The committed results files of the validation studies (``validation/results``, one JSON
    per study: its runs' scenes, results and cost); None where there are none."""
    try:
        where = reference_dir() / "results"
    except GranflowError:
        return None
    return where if where.is_dir() else None


def profiles_dir() -> Path:
    """Named speed/accuracy profiles (fast.yaml)."""
    return data_dir("profiles")


def user_cache_dir() -> Path:
    """granflow's folder in the user's cache (``$XDG_CACHE_HOME/granflow``, else ``~/.cache/granflow``)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "granflow"


def mesh_cache_dir() -> Path:
    """Where generated STL meshes are cached: GRANFLOW_MESH_CACHE, else the checkout's
    ``meshes/cache``, else ``$XDG_CACHE_HOME/granflow/meshes`` (``~/.cache``)."""
    env = os.environ.get("GRANFLOW_MESH_CACHE")
    if env:
        return Path(env)
    root = checkout_root()
    if root is not None and (root / "meshes").is_dir():
        return root / "meshes" / "cache"
    return user_cache_dir() / "meshes"
