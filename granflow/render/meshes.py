"""Wall meshes on disk: a kind's meshes written as ASCII STL (LIGGGHTS reads ASCII), through a
cache keyed by their coordinates, into a run directory's ``meshes/`` folder.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np

from granflow.core.errors import RenderError
from granflow.core.files import atomic_write_text, replacing
from granflow.kinds.shapes import Mesh, edge_cross

__all__ = ["write_stl", "mesh_key", "build_meshes", "write_beads", "MESHES_JSON"]

MESHES_JSON = "meshes.json"


def write_stl(mesh: Mesh, path: Path) -> None:
    """Write an ASCII STL (LIGGGHTS reads ASCII STL), atomically."""
    import meshio  # only when a mesh is written: a mesh-cache hit needs none of it (0.1-0.2 s to import)

    pts, tris = mesh
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as tmp:
        meshio.write(tmp, meshio.Mesh(pts, [("triangle", tris)]), file_format="stl", binary=False)


def mesh_key(name: str, mesh: Mesh) -> str:
    """Content hash of a mesh (its coordinates rounded to 1e-12 m)."""
    pts, tris = mesh
    h = hashlib.sha256()
    h.update(name.encode())
    h.update(np.round(pts, 12).tobytes())
    h.update(tris.tobytes())
    return h.hexdigest()[:12]




def build_meshes(meshes: dict[str, Mesh], dest: Path, cache: Path | None = None) -> dict[str, Path]:
    """Write ``meshes`` (name -> mesh) into ``dest`` (via the cache when given); returns name -> path."""
    dest.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name, mesh in meshes.items():
        if np.any(np.linalg.norm(edge_cross(mesh), axis=1) <= 0):
            raise RenderError(f"mesh '{name}' has degenerate triangles (check the geometry sizes)")
        target = dest / f"{name}.stl"
        if cache is not None:
            cached = cache / f"{name}-{mesh_key(name, mesh)}.stl"
            if not cached.exists():
                write_stl(mesh, cached)
            shutil.copyfile(cached, target)
        else:
            write_stl(mesh, target)
        paths[name] = target
    atomic_write_text(dest / MESHES_JSON, json.dumps({k: v.name for k, v in paths.items()}, indent=1))
    return paths


def write_beads(centres: np.ndarray, path: Path) -> None:
    """Write fixed wall beads as the deck commands that create them (atom type ``${lining_type}``,
    a deck variable; positions in m), one bead per line."""
    lines = [f"create_atoms ${{lining_type}} single {x!r} {y!r} {z!r} units box"
             for x, y, z in np.asarray(centres, dtype=float).tolist()]
    atomic_write_text(path, "\n".join(lines) + "\n")
