"""Engine runners: each runs a rendered deck in a run directory and returns an ``EngineRun``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class EngineRun:
    exit_status: int
    wall_time_s: float
    version: str
    command: list[str]
    log_path: Path
    warnings: list[str] = field(default_factory=list)
    steps: int = 0
