"""Where granflow's data folders live: the checkout that holds the package (editable install)."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import GranflowError


def project_root() -> Path:
    """The folder holding ``templates/`` (override with GRANFLOW_HOME)."""
    env = os.environ.get("GRANFLOW_HOME")
    root = Path(env) if env else Path(__file__).resolve().parent.parent
    if not (root / "templates").is_dir():
        raise GranflowError(f"cannot find granflow's templates/ under {root}; install granflow from its "
                            "checkout with 'pip install -e .' or set GRANFLOW_HOME to the checkout")
    return root


def templates_dir() -> Path:
    return project_root() / "templates"


def mesh_cache_dir() -> Path:
    return project_root() / "meshes" / "cache"
