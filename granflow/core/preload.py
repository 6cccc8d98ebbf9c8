"""Imports made ahead, on a thread, while something else waits (the engine's run)."""

from __future__ import annotations

import importlib
import threading
from typing import Iterable

__all__ = ["preload"]


def preload(modules: Iterable[str]) -> threading.Thread:
    """Import ``modules`` on a daemon thread and return it (started). An import that fails is
    left to fail again, with its own message, where the module is really imported."""
    names = list(modules)

    def load() -> None:
        for name in names:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001  (reported by the real import)
                return

    t = threading.Thread(target=load, name="granflow-preload", daemon=True)
    t.start()
    return t
