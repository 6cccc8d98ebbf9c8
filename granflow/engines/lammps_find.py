"""Finding LAMMPS from PyPI's ``lammps[mpi]`` wheel: its Python module (with MPICH's
``libmpi.so.12`` preloaded from the environment), its ``lmp`` binary, MPICH's ``mpiexec``,
its version and packages. The two MPIs never mix: LIGGGHTS runs under Debian's OpenMPI,
LAMMPS under the wheel's MPICH, each launched by explicit path.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

from granflow.core.errors import EngineNotFound

__all__ = ["import_lammps", "open_lammps", "lmp_binary", "mpiexec", "child_env", "libmpi_path",
           "lammps_version", "find_lammps"]

_PACKAGES_OF_INTEREST = ("GRANULAR", "OPENMP", "EXTRA-FIX", "EXTRA-COMPUTE", "PYTHON", "KOKKOS", "GPU", "VTK")
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def venv_lib_candidates() -> list[Path]:
    """Folders that may hold MPICH's libmpi.so.12 for the PyPI lammps wheel."""
    import importlib.metadata  # 40 ms; only where LAMMPS runs

    out: list[Path] = []
    with contextlib.suppress(Exception):
        for f in importlib.metadata.files("mpich") or []:
            if "libmpi.so" in str(f):
                out.append(Path(str(f.locate())).parent)
                break
    out.append(Path(sys.prefix) / "lib")
    out.extend(Path(p) for p in os.environ.get("LD_LIBRARY_PATH", "").split(":") if p)
    return out


def libmpi_path() -> Path | None:
    for folder in venv_lib_candidates():
        cand = folder / "libmpi.so.12"
        if cand.exists():
            return cand.resolve()
    return None


_LAMMPS_MODULE: Any = None


def import_lammps() -> Any:
    """Import the ``lammps`` module, preloading MPICH's libmpi (RTLD_GLOBAL) first."""
    global _LAMMPS_MODULE
    if _LAMMPS_MODULE is not None:
        return _LAMMPS_MODULE
    libmpi = libmpi_path()
    if libmpi is not None:
        try:
            ctypes.CDLL(str(libmpi), mode=ctypes.RTLD_GLOBAL)
        except OSError as err:
            raise EngineNotFound(f"LAMMPS: cannot load MPICH library {libmpi}: {err}") from err
    try:
        import lammps  # noqa: PLC0415 (import only once the loader path is ready)
    except ImportError as err:
        raise EngineNotFound(
            "LAMMPS: Python module 'lammps' not installed (pip install 'lammps[mpi]')") from err
    _LAMMPS_MODULE = lammps
    return lammps


def open_lammps(cmdargs: list[str]) -> Any:
    lammps = import_lammps()
    try:
        return lammps.lammps(cmdargs=cmdargs)
    except OSError as err:  # liblammps.so failed to load (usually libmpi.so.12 missing)
        hint = "" if libmpi_path() else " (MPICH libmpi.so.12 not found: pip install mpich, or set LD_LIBRARY_PATH)"
        raise EngineNotFound(f"LAMMPS: cannot load the shared library: {err}{hint}") from err


def lmp_binary() -> Path:
    """The real ``lmp`` executable shipped in the wheel (not the Python entry-point script)."""
    lammps = import_lammps()
    exe = Path(lammps.__file__).parent / "lmp"
    if not exe.exists():
        raise EngineNotFound(f"LAMMPS: executable not found at {exe}")
    return exe


def mpiexec() -> Path:
    """MPICH's mpiexec of this environment, by explicit path."""
    libmpi = libmpi_path()
    cands = [Path(sys.prefix) / "bin" / "mpiexec"]
    if libmpi is not None:
        cands.insert(0, libmpi.parent.parent / "bin" / "mpiexec")
    for c in cands:
        if c.exists():
            return c
    raise EngineNotFound("LAMMPS: MPICH mpiexec not found in this environment (pip install mpich)")


def child_env() -> dict[str, str]:
    env = dict(os.environ)
    libmpi = libmpi_path()
    if libmpi is not None:
        env["LD_LIBRARY_PATH"] = ":".join(p for p in (str(libmpi.parent), env.get("LD_LIBRARY_PATH", "")) if p)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def _format_version(v: int) -> str:
    s = str(v)
    return f"{int(s[6:8])} {_MONTHS[int(s[4:6]) - 1]} {s[0:4]}"


_VERSION: str | None = None


def lammps_version() -> str:
    """LAMMPS version as its log banner writes it, e.g. ``'LAMMPS (22 Jul 2025 - Update 4)'``."""
    global _VERSION
    if _VERSION is None:
        banner = ""
        with contextlib.suppress(Exception):
            banner = subprocess.run([str(lmp_binary()), "-h"], capture_output=True, text=True,
                                    env=child_env(), timeout=60).stdout
        m = re.search(r"Simulator - (.+?)\s*$", banner, re.M)
        if m:
            _VERSION = f"LAMMPS ({m.group(1)})"
        else:
            lmp = open_lammps(["-log", "none", "-screen", "none", "-nocite"])
            try:
                _VERSION = f"LAMMPS ({_format_version(lmp.version())})"
            finally:
                lmp.close()
    return _VERSION


def find_lammps() -> dict[str, Any]:
    """Describe the installed LAMMPS for ``granflow engines``.

    Keys: engine, version, module (path), executable, mpiexec, mpi (flavour and version),
    mpi_support, GRANULAR, OPENMP (bools), packages (those of interest to granflow that are
    present), n_packages (all installed), pypi (wheel version).
    Raises :class:`EngineNotFound` if the module or its shared library cannot be loaded.
    """
    lammps = import_lammps()
    import importlib.metadata

    lmp = open_lammps(["-log", "none", "-screen", "none", "-nocite"])
    try:
        packages = sorted(lmp.installed_packages)
        mpi_support = bool(lmp.has_mpi_support)
    finally:
        lmp.close()
    try:
        mpich = "MPICH " + importlib.metadata.version("mpich")
    except importlib.metadata.PackageNotFoundError:
        mpich = "unknown"
    info: dict[str, Any] = {
        "engine": "lammps",
        "version": lammps_version(),
        "module": str(Path(lammps.__file__).parent),
        "executable": str(lmp_binary()),
        "mpi": mpich,
        "mpi_support": mpi_support,
        "GRANULAR": "GRANULAR" in packages,
        "OPENMP": "OPENMP" in packages,
        "packages": " ".join(p for p in _PACKAGES_OF_INTEREST if p in packages),
        "n_packages": len(packages),
    }
    with contextlib.suppress(Exception):
        info["mpiexec"] = str(mpiexec())
    with contextlib.suppress(importlib.metadata.PackageNotFoundError):
        info["pypi"] = importlib.metadata.version("lammps")
    return info

