"""Bad scenes are refused before launch with one line naming the key; nothing is launched."""

from __future__ import annotations

import copy
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
import yaml

from granflow.scene.checks import SceneWarning
from granflow.core.errors import SceneError
from granflow.scene.loading import load_scene, load_yaml, scene_from_dict

ROOT = Path(__file__).resolve().parent.parent
HOPPER = load_yaml(ROOT / "inputs" / "hopper.yaml")
TUMBLER = load_yaml(ROOT / "inputs" / "tumbler.yaml")


def mutate(base: dict, path: str, value) -> dict:
    d = copy.deepcopy(base)
    *parents, last = path.split(".")
    node = d
    for p in parents:
        node = node.setdefault(p, {})
    if value is DELETE:
        node.pop(last)
    else:
        node[last] = value
    return d


DELETE = object()
NAN, INF = float("nan"), float("inf")

# (base, dotted key, value, text the message must contain)
BAD = [
    (HOPPER, "material.frictoin", 0.5, "material.frictoin: unknown key (did you mean 'material.friction'?)"),
    (HOPPER, "geometry.orifice_diam", 0.01, "geometry.orifice_diam: unknown key"),
    (HOPPER, "colour", "red", "colour: unknown key"),
    (HOPPER, "run.dump.every", 3, "run.dump.every: unknown key"),
    (HOPPER, "material.youngs_modulus", DELETE, "material.youngs_modulus: required value is missing"),
    (HOPPER, "particles.diameter", DELETE, "particles: give exactly one of 'diameter', 'distribution' or 'normal'"),
    (HOPPER, "material.youngs_modulus", -5e6, "material.youngs_modulus: Input should be greater than 0"),
    (HOPPER, "material.youngs_modulus", 0, "material.youngs_modulus"),
    (HOPPER, "material.youngs_modulus", NAN, "material.youngs_modulus: Input should be a finite number"),
    (HOPPER, "material.density", INF, "material.density: Input should be a finite number"),
    (HOPPER, "material.density", "heavy", "material.density: Input should be a valid number"),
    (HOPPER, "material.restitution", 0.0, "material.restitution: Input should be greater than 0"),
    (HOPPER, "material.restitution", 1.2, "material.restitution: Input should be less than or equal to 1"),
    (HOPPER, "material.friction", -0.1, "material.friction: Input should be greater than or equal to 0"),
    (HOPPER, "material.rolling_friction", -0.01, "material.rolling_friction"),
    (HOPPER, "material.poisson_ratio", 0.5, "material.poisson_ratio: Input should be less than 0.5"),
    (HOPPER, "material.poisson_ratio", -1.0, "material.poisson_ratio: Input should be greater than -1"),
    (HOPPER, "material.rolling_model", "magic", "material.rolling_model"),
    (HOPPER, "material.rolling_model", "sds", "material.rolling_model: 'sds' is the LAMMPS rolling model"),
    (HOPPER, "material.twisting_friction", 0.1, "material.twisting_friction: LIGGGHTS 3.8.0 has no twisting"),
    (HOPPER, "material.rolling_damping", 0.3, "material.rolling_damping: only used with LIGGGHTS rolling_model 'epsd'"),
    (HOPPER, "particles.diameter", 0.0, "particles.diameter: Input should be greater than 0"),
    (HOPPER, "particles.diameter", -0.002, "particles.diameter"),
    (HOPPER, "geometry.orifice_diameter", 0.0015, "geometry.orifice_diameter: 0.0015 m is not larger than the largest particle"),
    (HOPPER, "geometry.orifice_diameter", 0.05, "orifice_diameter (0.05 m) must be smaller than silo_diameter"),
    (HOPPER, "geometry.silo_diameter", -0.04, "geometry.silo_diameter"),
    (HOPPER, "geometry.kind", "funnel", "geometry"),
    (HOPPER, "geometry.bottom", "conical", "bottom 'conical' needs 'cone_half_angle'"),
    (HOPPER, "geometry.cone_half_angle", 30, "'cone_half_angle' is only used with bottom: conical"),
    (HOPPER, "geometry.silo_height", 0.03, "geometry.fill_height: 0.035 m is above silo_height"),
    (HOPPER, "geometry.silo_height", 0.04, "geometry.silo_height: 0.04 m is too low"),
    (HOPPER, "geometry.fill_height", DELETE, "geometry.fill_height: give the bed height, or particles.count"),
    (HOPPER, "run.timestep_fraction", 1.5, "run.timestep_fraction: timestep"),
    (HOPPER, "run.timestep", 1e-3, "give 'timestep' or 'timestep_fraction', not both"),
    (HOPPER, "run.seeds", [1234, 10007, 10009], "run.seeds: 1234 is not a prime above 10000"),
    (HOPPER, "run.seeds", [10008, 10007, 10009], "run.seeds: 10008 is not a prime above 10000"),
    (HOPPER, "run.seeds", [10007], "run.seeds: needs 3 seeds"),
    (HOPPER, "run.dump.columns", ["id", "x", "y"], "run.dump.columns: dump columns must include 'z'"),
    (HOPPER, "run.dump.columns", ["id", "x", "y", "z", "shell"], "run.dump.columns"),
    (HOPPER, "name", "bad name; shell rm -rf /", "name: value"),
    (HOPPER, "name", "x" * 65, "name: must be 1-64 characters"),
    (HOPPER, "material.rolling_model", "cdt\nshell touch /tmp/pwned", "material.rolling_model: value"),
    (HOPPER, "material.rolling_model", "cdt # comment", "not allowed"),
    (HOPPER, "material.rolling_model", "${x}", "not allowed"),
    (HOPPER, "material.rolling_model", "cdt &", "not allowed"),
    (HOPPER, "engine", "lammps; shell ls", "engine: value"),
    (HOPPER, "engine", "gromacs", "engine: Input should be 'liggghts' or 'lammps'"),
    (HOPPER, "gravity", 0, "gravity: Input should be greater than 0"),
    (TUMBLER, "geometry.rpm", 10, "give exactly one of 'rpm' or 'froude'"),
    (TUMBLER, "geometry.froude", DELETE, "give exactly one of 'rpm' or 'froude'"),
    (TUMBLER, "geometry.fill_fraction", 1.2, "geometry.fill_fraction: Input should be less than or equal to 0.9"),
    (TUMBLER, "geometry.fill_fraction", 0, "geometry.fill_fraction: Input should be greater than 0"),
    (TUMBLER, "geometry.radius", 0.004, "geometry.radius: 0.004 m is under 3 particle diameters"),
    (TUMBLER, "geometry.length", 0.001, "geometry.length: 0.001 m is shorter than one particle"),
    (TUMBLER, "geometry.end_walls", "glass", "geometry.end_walls"),
    (TUMBLER, "run.rotate.duration", -1, "run.rotate.duration"),
]


@pytest.mark.parametrize("base,key,value,expect", BAD, ids=[f"{k}={v!r}"[:60] for _, k, v, _ in BAD])
def test_bad_scene_is_refused_naming_the_key(base, key, value, expect):
    with pytest.raises(SceneError) as info:
        scene_from_dict(mutate(base, key, value))
    msg = str(info.value)
    assert expect in msg
    assert "\n" not in msg


def test_timestep_between_20_and_100_percent_warns():
    with pytest.warns(SceneWarning, match="Rayleigh time"):
        scene_from_dict(mutate(HOPPER, "run.timestep_fraction", 0.5))


def test_timestep_above_rayleigh_accepted_only_when_forced():
    d = mutate(HOPPER, "run.timestep_fraction", 1.5)
    d["run"]["force_timestep"] = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert scene_from_dict(d).run.timestep_fraction == 1.5


def test_too_soft_beads_are_refused_with_the_modulus_that_would_do():
    from granflow.scene.checks import MAX_OVERLAP_FRACTION, impact_overlap_fraction
    from granflow.scene.plan import make_plan

    ok = scene_from_dict(HOPPER)
    plan = make_plan(ok)
    ov = impact_overlap_fraction(5e6, 0.3, 2500.0, plan.d_mean, plan.v_expected)
    assert 0.02 < ov < 0.10  # the default hopper: a few percent of a diameter, no warning
    with pytest.raises(SceneError, match=r"material.youngs_modulus: 2e\+04 Pa is too soft") as e:
        scene_from_dict(mutate(HOPPER, "material.youngs_modulus", 2e4))
    e_min = float(str(e.value).rsplit("at least ", 1)[1].split()[0])
    # the modulus it names is (just) accepted, and a little softer is not
    with pytest.warns(SceneWarning, match=r"overlap 2[45]\.\d% of their diameter"):
        scene_from_dict(mutate(HOPPER, "material.youngs_modulus", 1.02 * e_min))
    assert impact_overlap_fraction(0.98 * e_min, 0.3, 2500.0, plan.d_mean, plan.v_expected) > MAX_OVERLAP_FRACTION
    with pytest.warns(SceneWarning, match=r"overlap 1\d\.\d% of their diameter"):
        scene_from_dict(mutate(HOPPER, "gravity", 25.0))  # faster impacts: deeper overlaps


def test_scene_id_normalises_types_and_ignores_name():
    a = scene_from_dict(mutate(HOPPER, "material.density", 2500))
    b = scene_from_dict(mutate(mutate(HOPPER, "material.density", 2500.0), "name", "another-name"))
    assert a.scene_id() == b.scene_id()
    c = scene_from_dict(mutate(HOPPER, "material.density", 2501.0))
    assert c.scene_id() != a.scene_id()


def test_default_scenes_are_valid():
    for f in ("hopper", "tumbler"):
        load_scene(ROOT / "inputs" / f"{f}.yaml")


@pytest.mark.parametrize("content,expect", [
    (b"", "scene file is empty"),
    (b"\x00\x01\x02binary", "binary content"),
    (b"- just\n- a list\n", "a scene must be a YAML mapping"),
    (b"name: [unclosed\n", "invalid YAML"),
    (b"\xff\xfe\xfa", "not a UTF-8 text file"),
    (b"!!python/object/apply:os.system ['echo pwned']\n", "invalid YAML"),
    (b"name: a\nmaterial: {density: 1}\nname: b\n", "line 3 invalid YAML (key 'name' given twice (first on line 1))"),
    (b"material:\n  density: 2500\n  friction: 0.5\n  density: 2600\n", "key 'density' given twice (first on line 2)"),
])
def test_unreadable_files_get_a_clear_error(tmp_path, content, expect):
    f = tmp_path / "scene.yaml"
    f.write_bytes(content)
    with pytest.raises(SceneError, match=re.escape(expect)):
        load_scene(f)


def test_merge_keys_may_still_be_overridden(tmp_path):
    # '<<: *base' then a key of its own is how YAML overrides a shared block: not a repeat
    f = tmp_path / "m.yaml"
    f.write_text("base: &b {friction: 0.5, density: 2500}\nmaterial:\n  <<: *b\n  friction: 0.3\n")
    assert load_yaml(f)["material"] == {"friction": 0.3, "density": 2500}


def test_cli_prints_one_line_and_launches_nothing(tmp_path):
    f = tmp_path / "typo.yaml"
    f.write_text(yaml.safe_dump(mutate(HOPPER, "material.frictoin", 0.5)))
    out = tmp_path / "runs"
    p = subprocess.run([sys.executable, "-m", "granflow", "run", str(f), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 1
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granflow: error: ")
    assert "material.frictoin: unknown key" in lines[0] and "Traceback" not in p.stderr
    assert not out.exists()


def test_cli_missing_file(tmp_path):
    p = subprocess.run([sys.executable, "-m", "granflow", "check", str(tmp_path / "nope.yaml")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "cannot read scene file" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("base,key,value,expect", BAD, ids=[f"cli:{k}={v!r}"[:60] for _, k, v, _ in BAD])
def test_every_bad_scene_through_the_cli_is_one_line_and_launches_nothing(tmp_path, capsys, base, key, value,
                                                                        expect):
    from granflow.cli import main

    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(mutate(base, key, value), allow_unicode=True))
    out = tmp_path / "runs"
    rc = main(["run", str(f), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert [ln for ln in err if ln.startswith("granflow: error: ")] == [err[-1]]
    assert expect in err[-1] and "Traceback" not in "\n".join(err)
    assert not out.exists()
