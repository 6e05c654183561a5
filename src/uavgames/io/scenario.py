"""Scenario files: YAML -> validated, frozen configuration.

A scenario is a YAML mapping validated by the pydantic model
:class:`Scenario` (unknown keys are rejected, every float must be finite).
Built-in scenarios live in ``uavgames/scenarios/*.yaml`` (the repository's
top-level ``scenarios/`` links there).  Overrides use dotted keys,
``trajectory.omega=0.7``, with values parsed as YAML.

Every problem raises :class:`~uavgames.errors.ScenarioError` naming the field,
e.g. ``scenario 'x.yaml': field 'sim.dt': Input should be greater than 0``.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uavgames.errors import ScenarioError

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
PosVec3 = tuple[PosFloat, PosFloat, PosFloat]
NonNegVec3 = tuple[NonNegFloat, NonNegFloat, NonNegFloat]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class VehicleConfig(_Model):
    """Quadrotor constants (seed section 2.4.3); see :class:`~uavgames.models.quadrotor.QuadrotorParams`."""

    mass: PosFloat = 0.467
    arm: PosFloat = 0.1785
    k_thrust: PosFloat = 8e-6
    d_drag: PosFloat = 2e-7
    inertia: PosVec3 = (2.24e-3, 2.99e-3, 4.80e-3)
    omega_max: Annotated[float, Field(gt=0)] | None = None


class PIDConfig(_Model):
    """Attitude PID gains (2.15), seed Table 1 (roll, pitch, yaw)."""

    P: NonNegVec3 = (6.42, 6.42, 4.82)
    D: NonNegVec3 = (5.54, 5.54, 7.89)
    I: NonNegVec3 = (1.85, 1.85, 0.11)


class GainsConfig(_Model):
    """Backstepping gains K1, K2 (diagonals) of (2.22) and the attitude PID."""

    K1: PosVec3 = (2.0, 2.0, 3.0)
    K2: PosVec3 = (1.5, 1.5, 3.0)
    attitude_pid: PIDConfig = PIDConfig()


class TrajectoryConfig(_Model):
    """Reference trajectory: ``hover``, ``takeoff``, ``circle`` or ``figure8``."""

    kind: Literal["hover", "takeoff", "circle", "figure8"] = "circle"
    z: FiniteFloat = 1.0
    radius: PosFloat = 1.0
    omega: PosFloat = 0.5
    ramp_start: NonNegFloat = 10.0
    track_start: NonNegFloat = 15.0
    loops: PosFloat = 1.0
    center: tuple[FiniteFloat, FiniteFloat] = (0.0, 0.0)
    yaw: FiniteFloat = 0.0
    takeoff_from: FiniteFloat = 0.0
    takeoff_duration: PosFloat = 4.0

    @model_validator(mode="after")
    def _times(self) -> "TrajectoryConfig":
        if self.kind in ("circle", "figure8") and not self.track_start > self.ramp_start:
            raise ValueError(f"track_start ({self.track_start}) must be later than ramp_start ({self.ramp_start})")
        return self


class InitialConfig(_Model):
    """Initial state of the vehicle (Earth frame, z up)."""

    position: Vec3 = (0.0, 0.0, 1.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    euler: Vec3 = (0.0, 0.0, 0.0)
    rates: Vec3 = (0.0, 0.0, 0.0)


class SimSettings(_Model):
    """Fixed-step simulation settings (see :class:`~uavgames.sim.quadsim.SimConfig`)."""

    t_final: PosFloat = 40.0
    dt: PosFloat = 0.002
    control_dt: PosFloat = 0.002
    integrator: Literal["rk4", "euler"] = "rk4"
    inner_loop: Literal["pid", "ideal"] = "pid"


class Scenario(_Model):
    """A single-UAV tracking scenario (seed Figs 9-10)."""

    name: str
    description: str = ""
    seed_figure: str = ""
    kind: Literal["single"] = "single"
    vehicle: VehicleConfig = VehicleConfig()
    gains: GainsConfig = GainsConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    initial: InitialConfig = InitialConfig()
    sim: SimSettings = SimSettings()

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("name must not be empty")
        return v


class GraphConfig(_Model):
    """Follower adjacency ``a_ij`` (i listens to j) and pinning gains ``g_i``."""

    adjacency: list[list[NonNegFloat]]
    pinning: list[NonNegFloat]


class DelayConfig(_Model):
    """Link delays (see :class:`~uavgames.formation.links.DelaySpec`)."""

    kind: Literal["constant", "per-link", "sinusoid"] = "constant"
    tau: NonNegFloat = 0.0
    per_link: list[list[NonNegFloat]] | None = None
    leader: list[NonNegFloat] | None = None
    amplitude: NonNegFloat = 0.0
    period: PosFloat = 1.0

    @model_validator(mode="after")
    def _square(self) -> "DelayConfig":
        if self.per_link is not None and any(len(r) != len(self.per_link) for r in self.per_link):
            raise ValueError(f"per_link must be a square N x N matrix of delays tau_ij; row lengths "
                             f"{[len(r) for r in self.per_link]}")
        return self


class LossConfig(_Model):
    """Packet loss (see :class:`~uavgames.formation.links.LossSpec`)."""

    kind: Literal["none", "bernoulli", "gilbert-elliott"] = "none"
    p: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.0
    p_gb: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.0
    p_bg: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 1.0
    loss_good: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.0
    loss_bad: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 1.0


class LinksConfig(_Model):
    """Communication model of the physical (per-link) formation simulation."""

    delay: DelayConfig = DelayConfig()
    loss: LossConfig = LossConfig()
    packet_period: PosFloat | None = None
    leader_accel: Literal["all", "pinned", "none"] = "all"
    seed: Annotated[int, Field(ge=0)] = 0


class SeedFormConfig(_Model):
    """Also simulate the seed's linear error equation (2.48) or (2.52) with delay ``tau``."""

    enabled: bool = False
    form: Literal["retarded", "distributed"] = "retarded"
    beta: FiniteFloat = 1.0
    tau: NonNegFloat = 0.0
    t_final: PosFloat = 60.0


class FormationInitial(_Model):
    """Leader start and each follower's initial position error w.r.t. its slot."""

    leader_position: Vec3 = (0.0, 0.0, 1.0)
    follower_error: list[Vec3] | None = None


class FormationScenario(_Model):
    """Leader-follower formation over a digraph (seed section 2.3-2.5, Figs 6-8, 12-15)."""

    name: str
    description: str = ""
    seed_figure: str = ""
    kind: Literal["formation"]
    vehicle: VehicleConfig = VehicleConfig()
    gains: GainsConfig = GainsConfig()
    leader: TrajectoryConfig = TrajectoryConfig()
    graph: GraphConfig
    offsets: list[Vec3] | list[FiniteFloat]
    initial: FormationInitial = FormationInitial()
    links: LinksConfig = LinksConfig()
    seed_form: SeedFormConfig = SeedFormConfig()
    sim: SimSettings = SimSettings()

    @model_validator(mode="after")
    def _shapes(self) -> "FormationScenario":
        n = len(self.graph.adjacency)
        if any(len(r) != n for r in self.graph.adjacency):
            raise ValueError(f"graph.adjacency must be square N x N; rows have lengths "
                             f"{[len(r) for r in self.graph.adjacency]}")
        if len(self.graph.pinning) != n:
            raise ValueError(f"graph.pinning needs {n} entries (one g_i per follower), got {len(self.graph.pinning)}")
        off = self.offsets
        if not (len(off) == n and all(isinstance(o, tuple) for o in off)) and not (
                len(off) == 3 * n and all(isinstance(o, float) for o in off)):
            raise ValueError(f"offsets must be {n} triples [dx, dy, dz] or {3 * n} numbers stacked as in (2.58); "
                             f"got {len(off)} entries")
        if self.initial.follower_error is not None and len(self.initial.follower_error) != n:
            raise ValueError(f"initial.follower_error needs {n} triples, got {len(self.initial.follower_error)}")
        return self


class HinfScenario(_Model):
    """The F-16 H-infinity static output-feedback study (seed chapter 4, Figs 20-25)."""

    name: str
    description: str = ""
    seed_figure: str = ""
    kind: Literal["hinf"]
    t_final: PosFloat = 10.0
    dt: PosFloat = 0.01
    seed: Annotated[int, Field(ge=0)] = 0


def builtin_dir() -> Path:
    """Folder of the built-in scenario files."""
    return Path(str(resources.files("uavgames") / "scenarios"))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))


def format_validation(err: ValidationError, source: str, what: str = "scenario",
                      schema_doc: str = "docs/architecture.md") -> str:
    """One-line message naming every invalid field of a pydantic error."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(top level)"
        msg = e["msg"]
        if e["type"] == "missing":
            msg = "this field is required"
        elif e["type"] == "extra_forbidden":
            msg = f"unknown field (check the spelling; see {schema_doc} for the schema)"
        elif e["type"] == "finite_number":
            msg = "must be a finite number (NaN and inf are not allowed)"
        lines.append(f"field '{loc}': {msg} (got {e.get('input')!r})")
    return f"{what} {source}: " + "; ".join(lines)


def set_dotted(data: dict, key: str, value: Any, source: str, what: str = "scenario") -> None:
    """Set ``data[a][b][c] = value`` for ``key = "a.b.c"``, creating mappings on the way."""
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(f"{what} {source}: override key {key!r} is malformed; use dotted.key=value")
    node = data
    for p in parts[:-1]:
        child = node.get(p)
        if child is None:
            child = node[p] = {}
        if not isinstance(child, dict):
            raise ScenarioError(f"{what} {source}: cannot set {key!r}: '{p}' is not a mapping")
        node = child
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value as YAML."""
    if "=" not in text:
        raise ScenarioError(f"override {text!r} has no '='; write it as dotted.key=value, e.g. sim.t_final=20")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"override {text!r}: value is not valid YAML ({exc})") from None
    return key.strip(), value


def load_data(source: str | Path) -> tuple[dict, str]:
    """Read a scenario mapping from a file path or a built-in name."""
    path = Path(source)
    if not path.exists():
        cand = builtin_dir() / f"{source}.yaml"
        if cand.exists():
            path = cand
        else:
            raise ScenarioError(
                f"scenario {str(source)!r} is neither a file nor a built-in name; built-in: "
                f"{', '.join(builtin_names())}"
            )
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario '{path}': not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario '{path}': top level must be a mapping of fields, got {type(data).__name__}")
    return data, str(path)


def validate(data: dict, source: str = "<dict>", overrides: list[str] | None = None) -> Scenario | FormationScenario:
    """Apply dotted overrides and validate.  The input mapping is not modified."""
    data = copy.deepcopy(data)
    for item in overrides or []:
        key, value = parse_override(item)
        set_dotted(data, key, value, source)
    model = {"formation": FormationScenario, "hinf": HinfScenario}.get(data.get("kind"), Scenario)
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation(err, repr(source))) from None


def load_scenario(source: str | Path, overrides: list[str] | None = None) -> Scenario | FormationScenario:
    """Load and validate a scenario file or built-in name, with ``--set`` overrides."""
    data, where = load_data(source)
    return validate(data, where, overrides)
