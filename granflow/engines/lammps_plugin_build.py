"""Building granflow's LAMMPS plugin (``pair_style rolling/chrono``, the drum reference's
rolling-friction torque; sources in ``lammps_plugin/``) against the LAMMPS that runs it.

LAMMPS loads a plugin only when it was built for its own version, so the plugin is compiled
from its sources with the headers the ``lammps`` wheel ships, once per source and LAMMPS
version, into granflow's cache (a few seconds), and copied into each run directory that
uses it: a run directory keeps what it ran.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

from granflow.core import paths
from granflow.core.errors import EngineNotFound
from granflow.core.files import replacing

from .lammps_contact import PLUGIN_FILE

SOURCES = ("pair_rolling_chrono.cpp", "pair_rolling_chrono.h", "fix_rolling_chrono_plates.cpp",
           "fix_rolling_chrono_plates.h", "plugin.cpp")
SOURCE_DIR = Path(__file__).resolve().parent / "lammps_plugin"


def _lammps_dir() -> Path:
    from .lammps_find import import_lammps

    return Path(import_lammps().__file__).resolve().parent


def _mpi_include() -> Path | None:
    """The folder holding the mpi.h of the MPICH that LAMMPS' wheel runs with."""
    from .lammps_find import libmpi_path

    libmpi = libmpi_path()
    for cand in ([libmpi.parent.parent / "include"] if libmpi else []) + [Path(sys.prefix) / "include"]:
        if (cand / "mpi.h").exists():
            return cand
    return None


def _compiler() -> list[str]:
    for cand in (os.environ.get("CXX"), shutil.which("c++"), shutil.which("g++"), shutil.which("clang++")):
        if cand:
            return [cand]
    raise EngineNotFound("rolling_model 'chrono' needs granflow's LAMMPS plugin, built with a C++ compiler: "
                         "none found (install g++, or set CXX)")


def build_plugin(dest: Path) -> Path:
    """Copy the plugin, built for this LAMMPS, to ``dest`` (a file path); returns ``dest``."""
    lammps_dir = _lammps_dir()
    include = lammps_dir / "include" / "lammps"
    if not (include / "pair.h").exists():
        raise EngineNotFound(f"rolling_model 'chrono' needs LAMMPS' headers to build granflow's plugin: "
                             f"{include} has none (the PyPI lammps wheel ships them)")
    key = hashlib.sha256()
    for name in SOURCES:
        key.update((SOURCE_DIR / name).read_bytes())
    key.update(str(lammps_dir).encode())
    key.update(str((lammps_dir / "liblammps.so").stat().st_mtime_ns if (lammps_dir / "liblammps.so").exists()
                   else 0).encode())
    built = paths.user_cache_dir() / "lammps-plugins" / key.hexdigest()[:16] / PLUGIN_FILE
    if not built.exists():
        built.parent.mkdir(parents=True, exist_ok=True)
        mpi = _mpi_include()
        if mpi is None:
            raise EngineNotFound("rolling_model 'chrono' needs MPICH's mpi.h to build granflow's LAMMPS plugin "
                                 "(pip install mpich)")
        cmd = [*_compiler(), "-std=c++17", "-O2", "-fPIC", "-shared", "-DLAMMPS_SMALLBIG",
               f"-I{include}", f"-I{lammps_dir / 'include'}", f"-I{SOURCE_DIR}", f"-I{mpi}",
               *(str(SOURCE_DIR / n) for n in SOURCES if n.endswith(".cpp")),
               f"-L{lammps_dir}", "-llammps", f"-Wl,-rpath,{lammps_dir}"]
        with replacing(built) as tmp:
            out = subprocess.run([*cmd, "-o", str(tmp)], capture_output=True, text=True)
            if out.returncode != 0:
                lines = [ln for ln in (out.stderr or out.stdout).splitlines() if "error" in ln] or ["(no message)"]
                raise EngineNotFound(f"building granflow's LAMMPS plugin failed: {lines[0].strip()}")
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with replacing(dest) as tmp:
        shutil.copyfile(built, tmp)
    return dest
