"""The exceptions granflow raises. The CLI prints ``str(err)`` on one line and exits non-zero."""

from __future__ import annotations


class GranflowError(Exception):
    """Base class: anything a user can act on."""


class SceneError(GranflowError):
    """A scene file is malformed, inconsistent or physically impossible."""


class RenderError(GranflowError):
    """A deck or mesh could not be produced from a valid scene."""


class EngineError(GranflowError):
    """The engine failed; the message carries the engine's own ERROR line."""

    def __init__(self, message: str, *, exit_status: int | None = None, log_tail: str = "") -> None:
        super().__init__(message)
        self.exit_status = exit_status
        self.log_tail = log_tail


class RunawayOutput(EngineError):
    """The engine printed without end while its step stood still (a damaged restart file
    makes LIGGGHTS repeat one warning until the disk is full)."""


class EngineNotFound(EngineError):
    """An engine executable or module is not installed."""


class BlowUpError(EngineError):
    """The run went numerically wrong (energy growth, NaN, deep overlaps, lost particles)."""


class RunDirError(GranflowError):
    """A run directory is incomplete, corrupt or does not match its scene."""


class DumpError(GranflowError):
    """A dump file is malformed or lacks a column the analysis needs."""


class AnalysisError(GranflowError):
    """The data do not allow the requested measurement (e.g. no steady window)."""
