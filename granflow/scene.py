"""Scene model: what a YAML scene file may say, validated before anything runs.

SI units throughout: metres, kilograms, seconds, pascals; angles in degrees;
gravity as a multiple of standard gravity (centrifuge experiments).
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import SceneError

NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")
#: Random packing fraction assumed when a fill is given as a height or fraction.
PACKING_FRACTION = 0.6


def _finite(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError("must be a finite number")
    return v


Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Restitution = Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class WallMaterial(_Strict):
    """Particle-wall values; each one left out falls back to the particle-particle value."""

    restitution: Restitution | None = None
    friction: NonNegative | None = None
    rolling_friction: NonNegative | None = None
    twisting_friction: NonNegative | None = None


class Material(_Strict):
    """Grain material (Hertz-Mindlin with rolling and twisting friction)."""

    youngs_modulus: Positive  # Pa
    poisson_ratio: Annotated[float, Field(gt=-1, lt=0.5, allow_inf_nan=False)]
    density: Positive  # kg/m^3
    restitution: Restitution  # normal coefficient of restitution
    friction: NonNegative  # sliding (Coulomb) friction coefficient
    rolling_friction: NonNegative = 0.0  # dimensionless mu_r
    #: LIGGGHTS: cdt | epsd | epsd2; LAMMPS: sds. None = the engine's default.
    rolling_model: Literal["cdt", "epsd", "epsd2", "sds"] | None = None
    #: Rolling viscous damping eta_r (LIGGGHTS epsd only).
    rolling_damping: NonNegative | None = None
    twisting_friction: NonNegative = 0.0  # dimensionless (LAMMPS marshall/sds only)
    wall: WallMaterial = WallMaterial()

    def wall_value(self, key: str) -> float:
        """Particle-wall value of ``key``, falling back to the particle-particle one."""
        v = getattr(self.wall, key)
        return getattr(self, key) if v is None else v


class SizeClass(_Strict):
    diameter: Positive  # m
    fraction: Positive  # mass or number fraction (normalised)


class Particles(_Strict):
    """Spheres: one diameter or a discrete size distribution."""

    diameter: Positive | None = None  # m
    distribution: list[SizeClass] | None = None
    fractions: Literal["mass", "number"] = "number"
    #: Number of particles; if absent it follows from the geometry's fill.
    count: Annotated[int, Field(gt=0, le=5_000_000)] | None = None

    @model_validator(mode="after")
    def _one_size(self) -> "Particles":
        if (self.diameter is None) == (self.distribution is None):
            raise ValueError("give exactly one of 'diameter' or 'distribution'")
        if self.distribution is not None and len(self.distribution) == 0:
            raise ValueError("'distribution' is empty")
        return self

    @property
    def classes(self) -> list[SizeClass]:
        """Size classes with fractions normalised to 1."""
        if self.distribution is None:
            return [SizeClass(diameter=self.diameter, fraction=1.0)]
        total = sum(c.fraction for c in self.distribution)
        return [SizeClass(diameter=c.diameter, fraction=c.fraction / total) for c in self.distribution]

    @property
    def d_min(self) -> float:
        return min(c.diameter for c in self.classes)

    @property
    def d_max(self) -> float:
        return max(c.diameter for c in self.classes)

    def number_fractions(self) -> list[float]:
        """Number fraction of each class (mass fractions converted via d^3)."""
        cls = self.classes
        if self.fractions == "number":
            return [c.fraction for c in cls]
        w = [c.fraction / c.diameter**3 for c in cls]
        s = sum(w)
        return [x / s for x in w]

    def mean_volume(self) -> float:
        """Number-weighted mean particle volume [m^3]."""
        return sum(f * math.pi / 6 * c.diameter**3 for f, c in zip(self.number_fractions(), self.classes))

    def mass_fractions(self) -> list[float]:
        """Mass fraction of each class."""
        w = [f * c.diameter**3 for f, c in zip(self.number_fractions(), self.classes)]
        s = sum(w)
        return [x / s for x in w]


class Hopper(_Strict):
    """Cylindrical silo with a circular orifice centred at the origin (orifice plane z = 0)."""

    kind: Literal["hopper"]
    silo_diameter: Positive  # m
    orifice_diameter: Positive  # m
    bottom: Literal["flat", "conical"] = "flat"
    cone_half_angle: Annotated[float, Field(gt=0, lt=90, allow_inf_nan=False)] | None = None  # deg from vertical
    fill_height: Positive | None = None  # m, bed height above the orifice plane
    silo_height: Positive | None = None  # m, default: tall enough for the fill

    @model_validator(mode="after")
    def _shape(self) -> "Hopper":
        if self.orifice_diameter >= self.silo_diameter:
            raise ValueError(f"orifice_diameter ({self.orifice_diameter} m) must be smaller than "
                             f"silo_diameter ({self.silo_diameter} m)")
        if self.bottom == "conical" and self.cone_half_angle is None:
            raise ValueError("bottom 'conical' needs 'cone_half_angle' (degrees from vertical)")
        if self.bottom == "flat" and self.cone_half_angle is not None:
            raise ValueError("'cone_half_angle' is only used with bottom: conical")
        return self

    @property
    def cone_height(self) -> float:
        """Height of the conical section [m] (0 for a flat bottom)."""
        if self.bottom == "flat":
            return 0.0
        return (self.silo_diameter - self.orifice_diameter) / 2 / math.tan(math.radians(self.cone_half_angle))

    def volume_below(self, h: float) -> float:
        """Vessel volume between the orifice plane and height h [m^3]."""
        rs, ro, hc = self.silo_diameter / 2, self.orifice_diameter / 2, self.cone_height
        if hc == 0:
            return math.pi * rs**2 * h
        hh = min(h, hc)
        r_h = ro + (rs - ro) * hh / hc
        cone = math.pi * hh / 3 * (ro**2 + ro * r_h + r_h**2)
        return cone + math.pi * rs**2 * max(h - hc, 0.0)


class Tumbler(_Strict):
    """Rotating drum, axis along y through the origin, gravity along -z."""

    kind: Literal["tumbler"]
    radius: Positive  # m
    length: Positive  # m (along the axis)
    #: rough: rotating caps with wall friction; frictionless: static caps, mu = 0;
    #: periodic: no caps, periodic along the axis.
    end_walls: Literal["rough", "frictionless", "periodic"] = "rough"
    fill_fraction: Annotated[float, Field(gt=0, le=0.9, allow_inf_nan=False)] = 0.5
    rpm: Positive | None = None  # revolutions per minute
    froude: Positive | None = None  # Fr = omega^2 R / g_eff

    @model_validator(mode="after")
    def _rate(self) -> "Tumbler":
        if (self.rpm is None) == (self.froude is None):
            raise ValueError("give exactly one of 'rpm' or 'froude' for the rotation rate")
        return self


Geometry = Annotated[Union[Hopper, Tumbler], Field(discriminator="kind")]


class FillPhase(_Strict):
    max_time: Positive = 1.0  # s of simulated time allowed for insertion


class SettlePhase(_Strict):
    #: Settled when total kinetic energy < ke_ratio * N m g d (m, d: mean particle).
    ke_ratio: Positive = 1e-3
    check_interval: Positive = 0.01  # s between checks
    min_time: NonNegative = 0.05  # s
    max_time: Positive = 2.0  # s
    #: Particle-steps (particles x steps) of settling between checkpoints, about 10 min of one
    #: core; a stiff bed rings for long, a default scene settles before the first (null: none).
    checkpoint_psteps: Positive | None = 2e9


class DischargePhase(_Strict):
    duration: Positive = 2.0  # s, longest discharge simulated
    #: Stop once fewer than this fraction of the particles are left.
    end_fraction: Annotated[float, Field(ge=0, lt=1)] = 0.1
    record_interval: Positive = 0.005  # s between massflow table rows
    #: Stop once the steady mass rate's standard error is below this fraction of it
    #: (null: run until end_fraction or duration).
    target_rel_error: Annotated[float, Field(gt=0, lt=1)] | None = 0.02
    min_duration: NonNegative = 0.3  # s of discharge before early stopping is considered


class RotatePhase(_Strict):
    spinup: NonNegative = 0.5  # s of rotation before the analysed window
    duration: Positive = 1.0  # s analysed (the longest, with early stopping)
    #: Stop once the running angle's standard error is below this [deg] (null: full duration).
    target_stderr_deg: Positive | None = None
    min_frames: Annotated[int, Field(ge=3)] = 10  # frames before early stopping is considered


DEFAULT_DUMP_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass")
DumpColumn = Literal["id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz",
                     "omegax", "omegay", "omegaz", "radius", "mass"]


class DumpSpec(_Strict):
    interval: Positive = 0.02  # s between frames
    columns: list[DumpColumn] = list(DEFAULT_DUMP_COLUMNS)

    @field_validator("columns")
    @classmethod
    def _cols(cls, v: list[str]) -> list[str]:
        for need in ("x", "y", "z"):
            if need not in v:
                raise ValueError(f"dump columns must include '{need}'")
        if len(set(v)) != len(v):
            raise ValueError("dump columns repeat a name")
        return v


class RunControl(_Strict):
    #: Timestep as a fraction of the Rayleigh time of the smallest particle.
    timestep_fraction: Positive | None = None
    timestep: Positive | None = None  # s, explicit (exclusive with timestep_fraction)
    force_timestep: bool = False  # allow a step above the Rayleigh time
    seed: Annotated[int, Field(ge=0)] = 1
    #: Explicit LIGGGHTS seeds (three primes > 10000); default: derived from 'seed'.
    seeds: list[int] | None = None
    fill: FillPhase = FillPhase()
    settle: SettlePhase = SettlePhase()
    discharge: DischargePhase = DischargePhase()
    rotate: RotatePhase = RotatePhase()
    dump: DumpSpec = DumpSpec()
    thermo_interval: Positive = 0.01  # s between log lines
    #: Simulated time between engine restart files in the measuring phase (null: none);
    #: an interrupted run resumes from the last one.
    restart_interval: Positive | None = 0.25

    @model_validator(mode="after")
    def _dt(self) -> "RunControl":
        if self.timestep is not None and self.timestep_fraction is not None:
            raise ValueError("give 'timestep' or 'timestep_fraction', not both")
        return self


class Scene(_Strict):
    """A whole scene. ``scene_id()`` is its content hash (name and description excluded)."""

    name: str
    description: str = ""
    engine: Literal["liggghts", "lammps"] = "liggghts"
    gravity: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False)] = 1.0  # multiples of g
    material: Material
    particles: Particles
    geometry: Geometry
    run: RunControl = RunControl()

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not NAME_PATTERN.match(v):
            raise ValueError("must be 1-64 characters of letters, digits, '_', '.', '-' "
                             "(it reaches the deck, so nothing else is allowed)")
        return v

    @field_validator("description")
    @classmethod
    def _descr(cls, v: str) -> str:
        if any(ch in v for ch in "\n\r\x00"):
            raise ValueError("must be one line")
        return v

    def canonical(self) -> dict[str, Any]:
        """Canonical, JSON-able parameters: defaults filled (but for :data:`ADDED_OPTIONS` at
        their default), floats normalised."""
        data = self.model_dump(mode="json", exclude={"name", "description"})
        for path, model in ADDED_OPTIONS.items():
            *outer, key = path
            d = data
            for k in outer:
                d = d[k]
            if d.get(key) == model.model_fields[key].default:
                del d[key]
        return _normalise(data)

    def scene_id(self) -> str:
        """Content hash of the canonical parameters (12 hex digits)."""
        blob = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:12]


#: Options added after scenes were first hashed, with the model that holds each: left out
#: of the canonical form (so of the scene id) while at their default, so that a new option
#: does not move every existing run to a new directory.
ADDED_OPTIONS: dict[tuple[str, ...], type[BaseModel]] = {("run", "settle", "checkpoint_psteps"): SettlePhase}


def _normalise(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _normalise(v) for k, v in sorted(obj.items())}
    if isinstance(obj, list):
        return [_normalise(v) for v in obj]
    if isinstance(obj, float) and obj.is_integer() and abs(obj) < 2**53:
        return float(obj)
    return obj


# ---------------------------------------------------------------- loading

def load_yaml(path: Path, what: str = "scene") -> dict[str, Any]:
    """Read a YAML mapping with the safe loader; errors name the file (a ``what`` file)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise SceneError(f"{path}: cannot read {what} file ({e.strerror})") from None
    if b"\x00" in raw:
        raise SceneError(f"{path}: not a YAML text file (binary content)")
    try:
        data = yaml.safe_load(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a UTF-8 text file") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise SceneError(f"{path}:{where} invalid YAML ({getattr(e, 'problem', e)})") from None
    if data is None:
        raise SceneError(f"{path}: {what} file is empty")
    if not isinstance(data, dict):
        raise SceneError(f"{path}: a {what} must be a YAML mapping, got {type(data).__name__}")
    return data


def load_scene(path: Path | str) -> Scene:
    """Load and validate a scene file (all checks that need no engine)."""
    path = Path(path)
    return scene_from_dict(load_yaml(path), source=str(path))


def scene_from_dict(data: dict[str, Any], base_dir: Path | None = None, *, source: str = "scene") -> Scene:
    """Validate a scene mapping; raises SceneError with one line naming the key.

    ``base_dir`` is accepted for scenes that reference files; no scene key is a path yet.
    """
    _check_strings(data, source)
    try:
        scene = Scene.model_validate(data)
    except ValidationError as e:
        raise SceneError(_format_validation(e, source)) from None
    from .checks import check_scene  # physics checks that need derived numbers

    check_scene(scene, source)
    return scene


_INJECTION = re.compile(r"[\n\r#$&;`|<>\\\x00]")


def _check_strings(obj: Any, source: str, path: str = "") -> None:
    """Refuse any string that could smuggle an engine command into a deck."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            if not isinstance(k, str):
                raise SceneError(f"{source}: {path or 'top level'}: key {k!r} is not a string")
            _check_strings(v, source, f"{path}.{k}" if path else k)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _check_strings(v, source, f"{path}[{i}]")
    elif isinstance(obj, str) and path != "description" and _INJECTION.search(obj):
        raise SceneError(f"{source}: {path}: value {obj!r} contains a character that is not allowed "
                         "(newline, '#', '$', '&', ';', '|', '`', '<', '>', '\\')")


def _format_validation(e: ValidationError, source: str) -> str:
    err = e.errors()[0]
    loc = [str(p) for p in err["loc"] if not (isinstance(p, str) and p in ("hopper", "tumbler"))]
    key = ".".join(loc) if loc else "top level"
    typ = err["type"]
    if typ == "extra_forbidden":
        parent_model = _model_at(loc[:-1])
        hint = ""
        if parent_model is not None:
            close = difflib.get_close_matches(loc[-1], list(parent_model.model_fields), n=1)
            if close:
                hint = f" (did you mean '{'.'.join(loc[:-1] + [close[0]])}'?)"
        msg = f"unknown key{hint}"
    elif typ == "missing":
        msg = "required value is missing"
    elif typ == "union_tag_invalid" or typ == "union_tag_not_found":
        msg = "geometry 'kind' must be 'hopper' or 'tumbler'"
    else:
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if "input" in err and not isinstance(err["input"], (dict, list)):
            msg += f" (got {err['input']!r})"
    more = f" [+{len(e.errors()) - 1} more]" if len(e.errors()) > 1 else ""
    return f"{source}: {key}: {msg}{more}"


def _model_at(loc: list[str]) -> type[BaseModel] | None:
    """The pydantic model class found at a location inside Scene, if any."""
    model: Any = Scene
    for part in loc:
        if part.isdigit():
            continue
        field = model.model_fields.get(part) if hasattr(model, "model_fields") else None
        if field is None:
            return None
        ann = field.annotation
        model = None
        for cand in _classes_in(ann):
            model = cand
            break
        if model is None:
            return None
    return model


def _classes_in(ann: Any) -> list[type[BaseModel]]:
    out = []
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    for a in getattr(ann, "__args__", ()) or ():
        out += _classes_in(a)
    if hasattr(ann, "__metadata__"):
        out += _classes_in(ann.__origin__)
    return out
