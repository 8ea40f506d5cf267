"""Scenarios and studies: plain data, validated with pydantic, loaded from TOML or YAML.

A **scenario** is one vehicle with one controller, a reference, a disturbance, sensors,
actuators, timing and a seed. A **study** is a named list of scenarios that differ only where
the comparison says: a base scenario plus, per variant, a dict of dotted-path overrides.

Units: SI and radians everywhere in a scenario, except where a field name ends in ``_deg``.
Per-DOF values are given as a table keyed by DOF name (``{x = 1.0, psi = 0.5}``; missing DOFs
take the default) or as a full list in DOF order.
"""

from __future__ import annotations

import copy
import csv
import io
import itertools
import json
import math
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from marinesmc import blocks as _blocks
from marinesmc.blocks import BlockSpec, ControllerSpec, ObserverSpec, PerDof
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import builtin_path, builtin_study_path
from marinesmc.stages.faults import FaultSpec, validate_faults

PosFloat = Annotated[float, Field(gt=0)]
#: the most components of an irregular sea (each costs a cosine per RK4 stage)
MAX_WAVE_COMPONENTS = 10_000
NonNegInt = Annotated[int, Field(ge=0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, strict=True, frozen=True)


# ------------------------------------------------------------------------------ vehicle
class Mismatch(_Strict):
    """Plant/model mismatch: the plant's coefficients are scaled, the controller keeps nominal."""

    scale: PosFloat = 1.0
    factors: dict[str, float] = {}


#: a vehicle parameter: a number, or (for a generic model such as fossen6) a vector or matrix
VehicleParam = float | list[float] | list[list[float]]


class VehicleSpec(_Strict):
    """The vehicle: a registered ``model`` with its ``variant``, ``params`` and ``options``, or a vehicle
    ``file`` (a path relative to the scenario, or a shipped name; see :mod:`marinesmc.vehicles.files`)
    whose contents are read into this section when the scenario loads (``name``, ``file_sha256``)."""

    model: str | None = None
    variant: str | None = None
    params: dict[str, VehicleParam] = {}
    options: dict[str, str] = {}
    mismatch: Mismatch = Mismatch()
    file: str | None = None
    file_sha256: str | None = None
    name: str | None = None

    @model_validator(mode="after")
    def _needs_model(self) -> VehicleSpec:
        if self.model is None:
            raise ValueError("vehicle.model: required (or vehicle.file)")
        return self


class InitialSpec(_Strict):
    """Initial state. ``from_reference`` starts on the reference: eta = eta_d(0), nu = J^-1 eta_d'(0)."""

    eta: PerDof | None = None
    nu: PerDof | None = None
    from_reference: bool = False


class TimingSpec(_Strict):
    duration: PosFloat
    plant_rate_hz: PosFloat = 1000.0
    control_rate_hz: PosFloat = 1000.0
    log_every: Annotated[int, Field(ge=1)] = 1
    max_abs_state: PosFloat = 1e6


# ------------------------------------------------------------------------------ reference
class SinTerm(_Strict):
    amplitude: float
    frequency: float  # rad/s
    phase: float = 0.0  # rad


class RefChannel(_Strict):
    """offset + rate*t + sum(amplitude*sin(frequency*t + phase))."""

    offset: float = 0.0
    rate: float = 0.0
    terms: list[SinTerm] = []


class RefConstant(_Strict):
    kind: Literal["constant"]
    value: PerDof = {}


class RefStep(_Strict):
    kind: Literal["step"]
    value: PerDof
    initial: PerDof = {}
    time: float = 0.0


class RefSinusoids(_Strict):
    kind: Literal["sinusoids"]
    channels: dict[str, RefChannel]
    heading: Literal["none", "tangent"] = "none"


class RefCircle(_Strict):
    """Horizontal circle: x = cx + R cos(w t + ph), y = cy + R sin(w t + ph); w < 0 is clockwise
    seen from above in NED (x north, y east)."""

    kind: Literal["circle"]
    center: list[float] = [0.0, 0.0]
    radius: PosFloat
    omega: float
    phase: float = 0.0
    depth: float = 0.0
    heading: Literal["tangent", "fixed"] = "tangent"
    psi: float = 0.0


class RefHelix(_Strict):
    """Circle plus a constant vertical rate: z = z0 + climb_rate*t (NED, positive down)."""

    kind: Literal["helix"]
    center: list[float] = [0.0, 0.0]
    radius: PosFloat
    omega: float
    phase: float = 0.0
    z0: float = 0.0
    climb_rate: float
    heading: Literal["tangent", "fixed"] = "tangent"
    psi: float = 0.0


class RefTable(_Strict):
    """Tabulated reference: times t (s, strictly increasing) and per-DOF values, or a CSV file
    with a header row ``t,<dof>,...``. Interpolated by a C2 cubic spline."""

    kind: Literal["table"]
    t: list[float] | None = None
    values: dict[str, list[float]] | None = None
    file: str | None = None
    heading: Literal["none", "tangent"] = "none"


class RefPath(_Strict):
    """A horizontal path through ``waypoints`` (x, y in m, earth frame) with circular corners of
    radius ``corner_radius`` (m), traversed at constant ``speed`` (m/s) from arc length ``start`` (m)
    at t = 0, heading along the path. ``closed`` joins the last waypoint to the first; an open path
    ends at its last point."""

    kind: Literal["path"]
    waypoints: list[list[float]]
    corner_radius: Annotated[float, Field(ge=0)] = 0.0
    speed: PosFloat
    start: float = 0.0
    closed: bool = True
    depth: float = 0.0


Reference = Annotated[
    RefConstant | RefStep | RefSinusoids | RefCircle | RefHelix | RefTable | RefPath, Field(discriminator="kind")
]


# ------------------------------------------------------------------------------ disturbance
class DistTerm(_Strict):
    amplitude: float
    frequency: float = 0.0  # rad/s
    phase: float = 0.0  # rad
    function: Literal["cos", "sin"] = "cos"
    t_on: float | None = None
    t_off: float | None = None


class DistChannel(_Strict):
    """offset + amplitude*f(frequency*t + phase) + sum(terms), with f = cos or sin, active in
    [t_on, t_off) (None = unbounded); each term may carry its own window."""

    offset: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    function: Literal["cos", "sin"] = "cos"
    t_on: float | None = None
    t_off: float | None = None
    terms: list[DistTerm] = []


class DistTable(_Strict):
    t: list[float] | None = None
    values: dict[str, list[float]] | None = None
    file: str | None = None


class WaveSpec(_Strict):
    """Irregular sea (see :mod:`marinesmc.stages.waves`) mapped to a disturbance by ``map``.

    ``chi_deg``: encounter angle between the forward speed and the wave direction (degrees, an edge
    unit); ``speed``: forward speed (m/s; default: the vehicle's U_e); ``seed``: random phases
    (default: the scenario seed). ``liu2019_foil``: the foil angle-of-attack map of the Liu spec
    section 4 for the hydrofoil, foils at body x = foil_x (aft, bow) and depths foil_depth (m)."""

    spectrum: Literal["pm_ittc", "pm", "jonswap"] = "pm_ittc"
    Hs: PosFloat
    Tp: PosFloat | None = None
    gamma: Annotated[float, Field(ge=1)] = 3.3
    omega_lo: PosFloat = 0.1
    omega_hi: PosFloat = 1.5
    d_omega: PosFloat = 0.04
    chi_deg: float = 45.0
    speed: float | None = None
    seed: NonNegInt | None = None
    map: Literal["liu2019_foil"] = "liu2019_foil"
    foil_x: list[float] = [-8.93, 8.93]
    foil_depth: list[PosFloat] = [2.0, 2.0]

    @field_validator("omega_hi")
    @classmethod
    def _band(cls, hi: float, info: ValidationInfo) -> float:
        lo = info.data.get("omega_lo")
        if lo is not None and not hi > lo:
            raise ValueError(f"must exceed omega_lo ({lo:g} rad/s), got {hi:g}")
        return hi

    @field_validator("d_omega")
    @classmethod
    def _components(cls, dw: float, info: ValidationInfo) -> float:
        lo, hi = info.data.get("omega_lo"), info.data.get("omega_hi")
        if lo is not None and hi is not None and (hi - lo) / dw > MAX_WAVE_COMPONENTS:
            raise ValueError(f"{dw:g} rad/s gives {(hi - lo) / dw:.3g} wave components; at most "
                             f"{MAX_WAVE_COMPONENTS} (raise d_omega)")
        return dw


class EnvironmentSpec(_Strict):
    """Water velocity field acting through relative-velocity damping and the inertial
    (Froude-Krylov + added-mass) force, for 6-DOF vehicles. ``airy_progressive``: deep-water wave
    along +x; ``airy_standing``: standing wave along x with an antinode at earth x = ``antinode_x``
    (m; nodes lie a quarter wavelength from it, where the water moves horizontally only); either
    amplitude ramps in over ``ramp`` s. ``height`` is the wave height H (amplitude H/2, m; for a
    standing wave the crest-to-trough height at the antinode), ``period`` the wave period (s),
    ``current`` a uniform earth-frame current (m/s, NED)."""

    kind: Literal["none", "current", "airy_progressive", "airy_standing"] = "none"
    height: Annotated[float, Field(ge=0)] = 0.0
    period: PosFloat = 2.0
    ramp: Annotated[float, Field(ge=0)] = 0.0
    antinode_x: float = 0.0
    current: list[float] = [0.0, 0.0, 0.0]
    g: PosFloat = 9.81


class DisturbanceSpec(_Strict):
    frame: Literal["body", "earth"] = "body"
    channels: dict[str, DistChannel] = {}
    table: DistTable | None = None
    waves: WaveSpec | None = None


class SensorDelay(_Strict):
    """Measurement delays in control samples."""

    eta: NonNegInt = 0
    nu: NonNegInt = 0


class SensorNoise(_Strict):
    """White Gaussian measurement noise, standard deviation per DOF (units of eta / nu)."""

    eta: PerDof = {}
    nu: PerDof = {}


class SensorDropout(_Strict):
    """Probability (per control sample, independent, seeded) that a measurement does not arrive and
    the controller keeps the previous one (sample and hold), for the pose ``eta`` and the velocity
    ``nu``; a dropped sample still passes through the delay line."""

    eta: Annotated[float, Field(ge=0, lt=1)] = 0.0
    nu: Annotated[float, Field(ge=0, lt=1)] = 0.0


class SensorSpec(_Strict):
    """Measurements fed to the observer and controller. ``velocity``: ``measured`` (nu from its own
    sensor, e.g. a DVL, with its own delay and noise) or ``differenced`` (no velocity sensor: nu =
    J(eta_m)^-1 (eta_m,k - eta_m,k-1) / Tc from the delayed, noisy pose, angles wrapped; the first
    control step uses the measured nu)."""

    delay: SensorDelay = SensorDelay()
    noise: SensorNoise = SensorNoise()
    velocity: Literal["measured", "differenced"] = "measured"
    dropout: SensorDropout = SensorDropout()


class ThrusterSpec(_Strict):
    """Thruster allocation chain (see :mod:`marinesmc.stages.thrusters`): ``layout`` bluerov2_heavy or
    custom ``positions``/``directions`` (body frame, m; x, y, z each, also on a surface vessel, whose
    inputs X, Y, N take those rows of the wrench); ``f_max`` normalisation thrust (N);
    ``model`` ideal (dead band + linear) or t200 (von Benzon polynomial); ``deadband_us`` the
    compensator's dead band, ``plant_deadband_us`` the thrusters' own (a mismatch option)."""

    layout: Literal["bluerov2_heavy", "custom"] = "bluerov2_heavy"
    positions: list[list[float]] | None = None
    directions: list[list[float]] | None = None
    f_max: PosFloat = 40.0
    #: ideal (dead band + linear), t200 (von Benzon polynomial) or quadratic (T = k n|n| in the propeller
    #: speed n, rad/s; needs k_thrust)
    model: Literal["ideal", "t200", "quadratic"] = "ideal"
    #: the largest forward and reverse thrust (N, positive; one number or one per thruster; default f_max)
    #: of the ideal and quadratic models
    forward_max: PosFloat | list[PosFloat] | None = None
    reverse_max: PosFloat | list[PosFloat] | None = None
    #: thrust coefficient k of the quadratic model (N s^2 / rad^2), and in reverse (default: k_thrust)
    k_thrust: PosFloat | None = None
    k_thrust_reverse: PosFloat | None = None
    deadband_us: list[float] = [1475.0, 1525.0]
    plant_deadband_us: list[float] = [1475.0, 1525.0]
    #: thrust dynamics per thruster: none, the T200 3rd-order lag (6136 s + 108700)/(s^3 + 89 s^2 + 9258 s
    #: + 108700) (von Benzon eq. 19), or (quadratic model) a first-order lag of the propeller speed with
    #: ``time_constant`` (s); each discretised exactly at the plant step
    lag: Literal["none", "t200", "first_order"] = "none"
    time_constant: PosFloat | None = None


class ActuatorSpec(_Strict):
    """Per-channel input saturation (units of the plant input), actuation delay (samples), an
    optional first-order actuator lag with time constant ``time_constant`` (s, 0 = none) and an
    optional rate limit per channel (units/s)."""

    #: per input channel (a table by name, or a list of every channel in order); empty table: no limits
    limit: dict[str, PosFloat] | Annotated[list[PosFloat], Field(min_length=1)] = {}
    lower: dict[str, float] = {}
    upper: dict[str, float] = {}
    delay: NonNegInt = 0
    time_constant: Annotated[float, Field(ge=0)] = 0.0
    #: maximum rate of the applied input per channel (units/s), applied per plant step; none by default
    rate_limit: dict[str, PosFloat] = {}
    thrusters: ThrusterSpec | None = None


class OutputSpec(_Strict):
    """What the command line stores in the Parquet file: every ``every``-th logged sample, or with
    ``rate_hz`` the samples at most that rate (Hz; every ``floor(log rate / rate_hz)``-th, at least 1).
    Give one of the two; a dotted override of one replaces the other. Metrics are always computed
    from the full log before that; the provenance records the stored interval as ``stored_every``."""

    every: Annotated[int, Field(ge=1)] | None = None
    rate_hz: PosFloat | None = None

    @model_validator(mode="after")
    def _one(self) -> OutputSpec:
        if self.every is not None and self.rate_hz is not None:
            raise ValueError("give output.every or output.rate_hz, not both")
        return self

    def stored_every(self, timing: TimingSpec) -> int:
        """How many logged samples per stored one, for runs with this timing."""
        if self.every is not None:
            return self.every
        if self.rate_hz is None:
            return 1
        log_rate = timing.control_rate_hz / timing.log_every  # logged samples per second
        return max(1, math.floor(log_rate / self.rate_hz * (1.0 + 1e-12)))


class MetricSpec(_Strict):
    """Options of the metrics: steady-state window [t0, t1] (s), settling band, channels."""

    steady_state_window: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None
    settling_band: PosFloat = 0.02
    settling_tolerance: PosFloat = 0.05
    channels: Annotated[list[str], Field(min_length=1)] | None = None
    #: threshold of the position settling time on ||(e_x, e_y)|| (m)
    position_tolerance: PosFloat = 0.1
    #: with avoidance: the tracking error (w.r.t. the nominal path) that counts as recovered (m)
    recovery_tolerance: PosFloat = 0.2
    #: observer metrics use samples from this time on (s; default: all)
    observer_from: float | None = None
    #: report angle errors and angle-valued inputs in degrees (an edge conversion; default rad)
    angle_unit: Literal["rad", "deg"] = "rad"

    @field_validator("steady_state_window")
    @classmethod
    def _window(cls, w: list[float] | None) -> list[float] | None:
        if w is not None and not (0 <= w[0] < w[1]):
            raise ValueError(f"must be [t0, t1] with 0 <= t0 < t1 (s), got {w}")
        return w


class Obstacle(_Strict):
    """A circular obstacle in the horizontal plane: at ``position`` (x, y, m) at time ``time`` (s),
    moving at constant ``velocity`` (m/s, earth frame); ``radius`` in m."""

    name: str = ""
    position: list[float]
    radius: PosFloat
    velocity: list[float] = [0.0, 0.0]
    time: float = 0.0


class AvoidanceSpec(_Strict):
    """Artificial potential field on the reference (see :mod:`marinesmc.stages.avoidance`): influence distance
    ``influence`` (rho0, m), gain ``gain`` (k_rep, m^3), offset clipped to ``max_offset`` (m),
    filtered by a second-order filter (``filter_omega`` rad/s, ``filter_zeta``); ``min_clearance``
    floors rho in the push (m); ``circulation`` adds a tangential push that leads the reference around
    an obstacle (see :mod:`marinesmc.stages.avoidance`)."""

    method: Literal["apf"] = "apf"
    influence: PosFloat = 5.0
    gain: PosFloat = 20.0
    max_offset: PosFloat = 4.0
    filter_omega: PosFloat = 1.0
    filter_zeta: PosFloat = 1.0
    min_clearance: PosFloat = 0.05
    #: circulation: tangential push as a fraction of the radial one (0 = plain Khatib field)
    circulation: Annotated[float, Field(ge=0)] = 1.0
    obstacles: list[Obstacle] = []


class GuidanceSpec(_Strict):
    """Path following by line of sight (see :mod:`marinesmc.stages.guidance`): a straight-line path through
    ``waypoints`` ([x, y] each, NED, m), a heading law (los, ilos, alos) with lookahead distance
    ``lookahead`` (Delta, m), the ILOS integral gain ``kappa`` (m/s) or the ALOS adaptation gain ``gamma``
    (rad/(m s)), the next segment once within ``switch_distance`` (m) of a segment's end, the surge speed
    ``speed`` (m/s) reached through a first-order filter of ``speed_time_constant`` (s; 0: at once), and
    the heading through Fossen's 3rd-order reference model (``heading_omega`` rad/s, ``heading_zeta``,
    yaw rate clipped to ``max_yaw_rate`` rad/s). The controller then tracks the surge speed and the
    heading: name its DOFs by velocity for x and y, e.g. ``controller.dofs = ["u", "psi"]``."""

    law: Literal["los", "ilos", "alos"] = "ilos"
    waypoints: Annotated[list[Annotated[list[float], Field(min_length=2, max_length=2)]], Field(min_length=2)]
    speed: PosFloat
    lookahead: PosFloat = 10.0
    kappa: Annotated[float, Field(ge=0)] = 0.0
    gamma: Annotated[float, Field(ge=0)] = 0.0
    switch_distance: Annotated[float, Field(ge=0)] = 5.0
    speed_time_constant: Annotated[float, Field(ge=0)] = 5.0
    heading_omega: PosFloat = 0.5
    heading_zeta: PosFloat = 1.0
    max_yaw_rate: PosFloat | None = None

    @model_validator(mode="after")
    def _gains(self) -> GuidanceSpec:
        other = {"ilos": "kappa", "alos": "gamma", "los": "none"}[self.law]
        if self.law != "ilos" and self.kappa != 0.0:
            raise ValueError(f"kappa is the ILOS gain; law = {self.law} takes {other}")
        if self.law != "alos" and self.gamma != 0.0:
            raise ValueError(f"gamma is the ALOS gain; law = {self.law} takes {other}")
        return self


class Vessel(_Strict):
    """One vessel of a fleet: its name and the dotted overrides that make its scenario from the base
    (e.g. ``{"reference.start" = 30.0, "initial.eta" = [34, -1, 0]}``)."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]+$")]
    set: dict[str, Any] = {}


class FleetSpec(_Strict):
    """Several vessels in one scenario, simulated in lockstep. Each has its own controller state and
    reference; obstacles are shared; with ``others_as_obstacles`` each vessel's potential field
    also avoids the others (circles of ``vessel_radius`` m), whose position and velocity it learns
    every ``exchange_period`` s (default: every control period) and extrapolates in between."""

    vessels: Annotated[list[Vessel], Field(min_length=1)]
    others_as_obstacles: bool = True
    vessel_radius: PosFloat = 0.65
    exchange_period: PosFloat | None = None


def _block_spec(section: str, v: Any) -> Any:
    """A controller's or observer's spec from plain data: the registered block of its ``kind`` validates
    it (errors name the field as ``section.field``). A spec instance passes through unchanged."""
    if isinstance(v, BlockSpec):
        return v
    if not isinstance(v, dict):
        raise ScenarioError(section, f"must be a table with a kind (got {type(v).__name__})")
    if "kind" not in v:
        raise ScenarioError(f"{section}.kind", "required field is missing")
    blk = _blocks.controller(v["kind"]) if section == "controller" else _blocks.observer(v["kind"])
    try:
        return blk.spec.model_validate(v)
    except ValidationError as exc:
        err = _validation_error(exc, blk.spec)
        field = section if err.field == "scenario" else f"{section}.{err.field}"
        raise ScenarioError(field, err.message) from None


#: a run's name: it names its files, so letters, digits and . _ + - = , only, not starting with a dot
RunName = Annotated[str, Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9_+\-=,][A-Za-z0-9._+\-=,]*$")]


class Scenario(_Strict):
    name: RunName
    description: str = ""
    paper: str | None = None
    seed: NonNegInt = 0
    vehicle: VehicleSpec
    initial: InitialSpec = InitialSpec()
    timing: TimingSpec
    reference: Reference = RefConstant(kind="constant", value={})
    disturbance: DisturbanceSpec = DisturbanceSpec()
    environment: EnvironmentSpec = EnvironmentSpec()
    #: the controller: any registered block (see marinesmc.blocks), chosen by its ``kind``
    controller: SerializeAsAny[ControllerSpec]
    #: the disturbance observer (default: none)
    observer: SerializeAsAny[ObserverSpec] = Field(default_factory=lambda: _block_spec("observer", {"kind": "none"}))
    #: plugin files (.py) that register blocks, relative to the scenario file; stored absolute once loaded
    plugins: list[str] = []
    avoidance: AvoidanceSpec | None = None
    #: path-following guidance (line of sight); it replaces the reference of x, y and psi
    guidance: GuidanceSpec | None = None
    fleet: FleetSpec | None = None
    sensors: SensorSpec = SensorSpec()
    actuators: ActuatorSpec = ActuatorSpec()
    #: timed actuator and sensor faults (``[[faults]]`` tables; see marinesmc.faults)
    faults: list[FaultSpec] = []
    metrics: MetricSpec = MetricSpec()
    output: OutputSpec = OutputSpec()
    #: choices made where a paper is ambiguous (A-n of the spec), recorded in every result
    options: dict[str, Any] = {}
    #: published numbers keyed "metric.channel" (e.g. "rmse.x"), copied into metric records
    paper_values: dict[str, float] = {}
    study: str | None = None
    variant: str | None = None

    @field_validator("controller", mode="before")
    @classmethod
    def _controller_block(cls, v: Any) -> Any:
        return _block_spec("controller", v)

    @field_validator("observer", mode="before")
    @classmethod
    def _observer_block(cls, v: Any) -> Any:
        return _block_spec("observer", v)

    @field_validator("faults", mode="before")
    @classmethod
    def _fault_events(cls, v: Any) -> Any:
        return validate_faults(v)

    def to_dict(self) -> dict[str, Any]:
        """Plain data that :func:`load_scenario` accepts back unchanged."""
        return self.model_dump(mode="json")


class Variant(_Strict):
    name: str
    description: str = ""
    set: dict[str, Any] = {}


class Distribution(_Strict):
    """One sampled field of a Monte Carlo study: exactly one of ``uniform = [lo, hi]``,
    ``normal = [mean, std]``, ``loguniform = [lo, hi]`` (0 < lo < hi), ``integers = [lo, hi]``
    (lo <= k < hi) or ``choice = [a, b, ...]`` (equally likely)."""

    uniform: list[float] | None = None
    normal: list[float] | None = None
    loguniform: list[float] | None = None
    integers: list[int] | None = None
    choice: list[Any] | None = None

    @model_validator(mode="after")
    def _one_valid_kind(self) -> Distribution:
        given = [k for k in _DIST_KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of uniform, normal, loguniform, integers, choice")
        k = given[0]
        v = getattr(self, k)
        if k == "choice":
            if not v:
                raise ValueError("choice needs at least one value")
        elif len(v) != 2:
            raise ValueError(f"{k} needs two numbers")
        elif k == "normal" and not v[1] >= 0:
            raise ValueError("normal needs [mean, std] with std >= 0")
        elif k in ("uniform", "integers") and not v[0] < v[1]:
            raise ValueError(f"{k} needs [lo, hi] with lo < hi")
        elif k == "loguniform" and not 0 < v[0] < v[1]:
            raise ValueError("loguniform needs [lo, hi] with 0 < lo < hi")
        return self

    def sample(self, rng: Any) -> Any:
        """One draw from the (validated) distribution."""
        if self.uniform is not None:
            return float(rng.uniform(*self.uniform))
        if self.normal is not None:
            return float(rng.normal(*self.normal))
        if self.loguniform is not None:
            return float(math.exp(rng.uniform(math.log(self.loguniform[0]), math.log(self.loguniform[1]))))
        if self.integers is not None:
            return int(rng.integers(*self.integers))
        return self.choice[int(rng.integers(0, len(self.choice)))]


_DIST_KINDS = ("uniform", "normal", "loguniform", "integers", "choice")


class MonteCarloSpec(_Strict):
    """Monte Carlo expansion of a study: every variant is run ``runs`` times; run i draws each field
    of ``vary`` (dotted paths, as in ``set``) from its own child of ``SeedSequence(seed)``, the same
    draw for every variant (common random numbers, so variants compare pairwise), and with
    ``reseed`` also takes its scenario ``seed`` (measurement noise) from that child. A run's draws do
    not depend on ``runs``: a longer study repeats the shorter one's first runs."""

    runs: Annotated[int, Field(ge=1, le=100000)]
    seed: NonNegInt = 0
    reseed: bool = True
    vary: dict[str, Distribution] = {}


class SweepRange(_Strict):
    """One axis of a grid sweep as a range: ``linspace = [lo, hi, n]`` (n evenly spaced values) or
    ``logspace = [lo, hi, n]`` (n values spaced evenly in log, 0 < lo; the values themselves, not their
    exponents)."""

    linspace: Annotated[list[float], Field(min_length=3, max_length=3)] | None = None
    logspace: Annotated[list[float], Field(min_length=3, max_length=3)] | None = None

    @model_validator(mode="after")
    def _one_range(self) -> SweepRange:
        given = [k for k in ("linspace", "logspace") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give a list of values, or exactly one of linspace = [lo, hi, n], logspace = [lo, hi, n]")
        lo, hi, n = getattr(self, given[0])
        if not (float(n).is_integer() and 1 <= n <= 10000):
            raise ValueError(f"n must be a whole number from 1 to 10000, got {n:g}")
        if given[0] == "logspace" and not (lo > 0 and hi > 0):
            raise ValueError("logspace needs lo > 0 and hi > 0 (the values, spaced evenly in log)")
        return self

    def values(self) -> list[float]:
        import numpy as np

        if self.linspace is not None:
            lo, hi, n = self.linspace
            return [float(v) for v in np.linspace(lo, hi, int(n))]
        lo, hi, n = self.logspace
        return [float(v) for v in np.geomspace(lo, hi, int(n))]


#: the largest number of runs a study may expand to (variants x sweep points x Monte Carlo draws)
MAX_STUDY_RUNS = 1_000_000


class Study(_Strict):
    name: str
    description: str = ""
    paper: str | None = None
    base: str | dict[str, Any]
    #: dotted overrides for every variant (applied before each variant's own ``set``)
    set: dict[str, Any] = {}
    variants: list[Variant]
    monte_carlo: MonteCarloSpec | None = None
    #: run by ``marinesmc reproduce`` without arguments (false: only when named)
    default: bool = True
    #: the variant that holds the paper's own reading (its spec's defaults) where every variant runs the
    #: proposed controller: the report lists where another reading does better (``findings``)
    reference: str | None = None
    #: the study whose claims this one re-tests under other conditions (its variants are that study's,
    #: by the same names or as ``<variant>-<condition>``, Monte Carlo draws included): the report marks
    #: each claim robust or fragile over them
    sensitivity_of: str | None = None
    #: a grid sweep: dotted paths (as in ``set``) to a list of values or a range; every variant runs at every
    #: point of their cartesian product (and, with ``monte_carlo``, every draw at every point)
    sweep: dict[str, Annotated[list[Any], Field(min_length=1)] | SweepRange] = {}
    #: the metric the report's sweep section plots against the swept values ("metric.channel"; default: the
    #: first the runs have of ss_position_rmse.xy, error_norm.all, position_rmse.xy, ss_rmse of the first DOF)
    sweep_metric: str | None = None


def monte_carlo_draws(mc: MonteCarloSpec) -> list[dict[str, Any]]:
    """The overrides of each Monte Carlo run: the sampled fields (and ``seed`` with ``reseed``)."""
    import numpy as np

    out = []
    for child in np.random.SeedSequence(mc.seed).spawn(mc.runs):
        rng = np.random.default_rng(child)
        draw: dict[str, Any] = {path: dist.sample(rng) for path, dist in mc.vary.items()}
        if mc.reseed:
            draw["seed"] = int(child.generate_state(1)[0])
        out.append(draw)
    return out


# ------------------------------------------------------------------------------ loading
#: the largest scenario, study or vehicle file read (bytes); tables (CSV) may be larger
MAX_FILE_BYTES = 8 * 2**20
MAX_TABLE_BYTES = 16 * 2**20
#: the largest resolved scenario (as JSON, tables inlined): every result file embeds it, and a Parquet
#: footer beyond some 64 MB cannot be read back
MAX_SCENARIO_BYTES = 16 * 2**20
#: the deepest nesting of tables and lists accepted in a scenario
MAX_DEPTH = 32


def read_limited(path: Path, field: str, limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (bad input: a one-line ScenarioError)."""
    try:
        if not path.is_file():
            what = "no such file" if not path.exists() else "not a regular file"
            raise ScenarioError(field, f"cannot read {path}: {what}")
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise ScenarioError(field, f"cannot read {path}: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise ScenarioError(field, f"{path} is larger than {limit // 2**20} MiB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(field, f"{path} is not UTF-8 text") from None


class _SafeYamlLoader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses aliases (no expansion bombs) and duplicate keys."""

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML's interface
        if self.check_event(yaml.AliasEvent):
            ev = self.peek_event()
            raise yaml.YAMLError(f"aliases (*{ev.anchor}) are not allowed (line {ev.start_mark.line + 1})")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):  # noqa: ANN001, ANN201
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.YAMLError(f"duplicate key {key!r} (line {key_node.start_mark.line + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r}")
        out[k] = v
    return out


def check_depth(data: Any, field: str = "scenario", limit: int = MAX_DEPTH) -> None:
    """Refuse tables and lists nested deeper than ``limit`` (iteratively: no recursion limit hit here)."""
    stack = [(data, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict | list):
            if d > limit:
                raise ScenarioError(field, f"nested deeper than {limit} levels")
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict) else node))


def parse_text(text: str, suffix: str, where: str, field: str = "file") -> Any:
    """Parse TOML, YAML (safe, no aliases) or JSON text; duplicate keys, integers too long to read and
    nesting deeper than :data:`MAX_DEPTH` are refused."""
    try:
        if suffix in (".yaml", ".yml"):
            data = yaml.load(text, Loader=_SafeYamlLoader)  # noqa: S506 - a SafeLoader subclass
        elif suffix == ".json":
            data = json.loads(text, object_pairs_hook=_no_duplicates)
        elif suffix == ".toml":
            data = tomllib.loads(text)
        else:
            raise ScenarioError(field, f"{where}: unknown format {suffix!r}; allowed: .toml, .yaml, .yml, .json")
    except RecursionError:
        raise ScenarioError(field, f"{where} is nested deeper than {MAX_DEPTH} levels") from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(field, f"{where} is not valid JSON: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(field, f"{where} is not valid TOML: {exc}") from None
    except yaml.YAMLError as exc:
        msg = " ".join(str(exc).split())
        raise ScenarioError(field, f"{where} is not valid YAML: {msg}") from None
    except ValueError as exc:  # a duplicate JSON key, an integer of thousands of digits
        raise ScenarioError(field, f"{where}: {' '.join(str(exc).split())[:200]}") from None
    check_depth(data, field)
    return data


def _read_file(path: Path) -> dict[str, Any]:
    data = parse_text(read_limited(path, "file"), path.suffix.lower(), str(path))
    if not isinstance(data, dict):
        raise ScenarioError("file", f"{path} must hold a table/mapping at the top level")
    return data


#: overrides that replace another field: setting one drops the other (they exclude each other; of two in one
#: set of overrides, the later wins: a study's ``set``, then a variant's, a sweep point, a draw, the user's)
_REPLACES = {("output", "every"): ("output", "rate_hz"), ("output", "rate_hz"): ("output", "every")}


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Return a copy of ``data`` with dotted-path overrides applied (``a.b.0.c = v``)."""
    out = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        parts = [p for p in str(key).split(".")]
        if not key or any(p == "" for p in parts):
            raise ScenarioError(str(key), "override path must be dotted names like timing.duration")
        node: Any = out
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(node, list):
                try:
                    idx = int(part)
                    node[idx]
                except (ValueError, IndexError):
                    raise ScenarioError(
                        ".".join(parts[: i + 1]), f"list index {part!r} out of range (length {len(node)})"
                    ) from None
                if last:
                    node[idx] = value
                else:
                    node = node[idx]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                    other = _REPLACES.get(tuple(parts))
                    if other is not None:  # the pair's other member gives way to the later override (a study's
                        node.pop(other[-1], None)  # set, a variant's, the user's --set: in that order)
                else:
                    if part not in node or node[part] is None:
                        node[part] = {}
                    node = node[part]
            else:
                raise ScenarioError(".".join(parts[:i]), "is a value, it has no fields to set")
    return out


def _union_tags() -> dict[str, set[str]]:
    """The ``kind`` tags of the discriminated union of references (blocks validate their own specs)."""
    import typing

    def members(t):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return [t]
        return [m for a in typing.get_args(t) for m in members(a)]

    return {"reference": {typing.get_args(m.model_fields["kind"].annotation)[0]
                          for m in members(Scenario.model_fields["reference"].annotation)}}


def _allowed_fields(model: type[BaseModel], loc: tuple) -> list[str] | None:
    """Field names allowed at ``loc`` (the path of an unknown field), where they can be resolved."""
    import typing

    cur: Any = model
    for part in loc[:-1]:
        if not (isinstance(cur, type) and issubclass(cur, BaseModel)):
            return None
        if part not in cur.model_fields:  # e.g. the tag of a discriminated union: not resolved
            return None
        ann = cur.model_fields[part].annotation
        args = [a for a in typing.get_args(ann) if isinstance(a, type) and issubclass(a, BaseModel)]
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            cur = ann
        elif len(args) == 1:
            cur = args[0]
        else:
            return None
    if isinstance(cur, type) and issubclass(cur, BaseModel):
        return list(cur.model_fields)
    return None


#: the names pydantic gives the members of a union (dict[str,float], list[constrained-float], ...): never a field
_TYPE_TAG = re.compile(r"^(dict|list|tuple|set|frozenset|str|int|float|bool|none|union|literal|nullable|chain|"
                       r"constrained-[\w-]+|function-[\w-]+|json-or-python|is-instance|lax-or-strict|tagged-union)"
                       r"(\[.*\])?$")


def _user_loc(loc: tuple) -> list[str]:
    """An error's path in the user's own names (pydantic's union member tags dropped)."""
    return [str(p) for p in loc if not (isinstance(p, str) and _TYPE_TAG.match(p))]


def _member_fits(err: dict[str, Any]) -> int:
    """0 where the error comes from the union member of the input's own type (a list given for a
    ``dict | list`` field: the list member's complaint is the useful one), else 1."""
    tags = [p for p in err["loc"] if isinstance(p, str) and _TYPE_TAG.match(p)]
    inp = err.get("input")
    kind = "list" if isinstance(inp, list) else "dict" if isinstance(inp, dict) else None
    return 0 if kind and tags and tags[-1].startswith(kind) else 1


def _validation_error(exc: ValidationError, model: type[BaseModel] | None = None) -> ScenarioError:
    errors = exc.errors()
    # a misspelt field also makes the real one "missing": report the misspelling first; of a union's
    # members, the one of the input's type
    errors.sort(key=lambda e: (0 if e["type"] == "extra_forbidden" else 1, _member_fits(e)))
    err = errors[0]
    parts = _user_loc(err["loc"])
    # pydantic puts the tag of a discriminated union into the path (controller.smc.k): drop it
    if len(parts) > 1 and parts[0] in _UNION_TAGS and parts[1] in _UNION_TAGS[parts[0]]:
        del parts[1]
    loc = ".".join(parts)
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown field"
        allowed = _allowed_fields(model, tuple(err["loc"])) if model is not None else None
        if allowed:
            import difflib

            close = difflib.get_close_matches(str(err["loc"][-1]), allowed, n=1)
            msg += f" (did you mean {close[0]!r}?)" if close else f"; allowed: {', '.join(allowed)}"
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif err["type"] == "value_error":  # a model's own check: its message without pydantic's prefix
        msg = msg.removeprefix("Value error, ")
    elif err["type"] in ("union_tag_invalid", "union_tag_not_found"):
        ctx = err.get("ctx", {})
        msg = f"kind must be one of {ctx.get('expected_tags', '')}"
    elif err["type"] == "string_pattern_mismatch" and parts and parts[-1] == "name":
        msg = "letters, digits and . _ + - = , only, not starting with a dot"
    inp = err.get("input")
    if err["type"] not in ("missing", "extra_forbidden") and not isinstance(inp, dict | list) and inp is not None:
        got = repr(inp)
        msg += f" (got {got if len(got) <= 60 else got[:57] + '...'})"
    return ScenarioError(loc or "scenario", msg)


def _fix_loc(data: dict[str, Any]) -> None:
    """Normalise fields that pydantic's discriminated union of references reports awkwardly."""
    val = data.get("reference")
    if isinstance(val, dict) and "kind" not in val:
        raise ScenarioError("reference.kind", "required field is missing")


def _kinds(d: dict[str, Any]) -> tuple[Any, Any]:
    """(controller kind, observer kind) of plain scenario data."""
    c, o = d.get("controller"), d.get("observer")
    return (c.get("kind") if isinstance(c, dict) else c, o.get("kind", "none") if isinstance(o, dict) else o)


def resolve(data: dict[str, Any], overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Apply overrides and expand a paper preset: ``preset.*`` overrides act on the preset before
    it expands, all others on the expanded scenario.

    Merging with a preset: a section the file gives itself (``[reference]``, ``[timing]``, ...)
    replaces the preset's section of that name whole; only ``options`` merges key by key (it records
    the preset's choices). To change one field of a preset's section, use a dotted override
    (``--set timing.duration=50``, a study's ``set``). Where the controller or observer kind ends up
    other than the preset's, the preset's controller label is dropped (the records then carry the
    kind), unless ``options.controller_label`` is given too."""
    overrides = overrides or {}
    pre = {k: v for k, v in overrides.items() if str(k) == "preset" or str(k).startswith("preset.")}
    post = {k: v for k, v in overrides.items() if k not in pre}
    data = apply_overrides(data, pre)
    if "preset" not in data:
        return apply_overrides(data, post)
    from marinesmc.studies.papers import expand_preset

    data = dict(data)
    own_opts = data.get("options")
    expanded = expand_preset(data.pop("preset"))
    merged = {**expanded, **data}
    if isinstance(expanded.get("options"), dict) and isinstance(own_opts, dict):
        merged["options"] = {**expanded["options"], **own_opts}
    out = apply_overrides(merged, post)
    opts = out.get("options")
    label_given = (isinstance(own_opts, dict) and "controller_label" in own_opts) or any(
        str(k) in ("options", "options.controller_label") for k in post)
    if isinstance(opts, dict) and "controller_label" in opts and not label_given and _kinds(out) != _kinds(expanded):
        out["options"] = {k: v for k, v in opts.items() if k != "controller_label"}
    return out


_UNION_TAGS: dict[str, set[str]] = {}


def scenario_from_dict(data: dict[str, Any], base_dir: Path | None = None) -> Scenario:
    """Validate plain data into a :class:`Scenario` (tables read from files are inlined)."""
    data = copy.deepcopy(data)
    if "preset" in data:
        data = resolve(data)
    if not _UNION_TAGS:
        _UNION_TAGS.update(_union_tags())
    _fix_loc(data)
    check_depth(data)
    _inline_table_files(data, base_dir)
    from marinesmc.vehicles import files as vehicle_files

    vehicle_files.inline(data, base_dir)
    try:
        size = len(json.dumps(data, default=str))
    except (TypeError, ValueError, RecursionError):
        size = 0  # not JSON-like: pydantic names the field below
    if size > MAX_SCENARIO_BYTES:
        raise ScenarioError("scenario", f"is {size / 2**20:.1f} MiB as JSON (tables included); at most "
                                        f"{MAX_SCENARIO_BYTES // 2**20} MiB, since every result file embeds it")
    load_plugins(data, base_dir)
    for sect in ("controller", "observer"):  # validated by their blocks, with the blocks' own field names
        if sect in data:
            data[sect] = _block_spec(sect, data[sect])
    if "faults" in data:  # validated per event by the model of its kind (errors name faults.<i>.<field>)
        data["faults"] = validate_faults(data["faults"])
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise _validation_error(exc, Scenario) from None
    _check_tables(sc)
    return sc


def load_plugins(data: dict[str, Any], base_dir: Path | None) -> None:
    """Import the plugin files a scenario names (relative to ``base_dir``, the scenario file's folder) and
    store their absolute paths in ``data["plugins"]``, so that any process can load them again."""
    plugins = data.get("plugins")
    if plugins is None:
        return
    if not isinstance(plugins, list) or not all(isinstance(p, str) and p for p in plugins):
        raise ScenarioError("plugins", "must be a list of file paths (strings)")
    out = []
    for i, p in enumerate(plugins):
        path = Path(p)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        _blocks.load_plugin(path, f"plugins.{i}")
        out.append(str(path.resolve()))
    data["plugins"] = out


def _read_csv_table(path: Path, field: str) -> tuple[list[float], dict[str, list[float]]]:
    text = read_limited(path, field, MAX_TABLE_BYTES)
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 3:
        raise ScenarioError(field, f"{path}: need a header row and at least 2 data rows")
    header = [h.strip() for h in rows[0]]
    if header[0] != "t":
        raise ScenarioError(field, f"{path}: first column must be 't' (s), got {header[0]!r}")
    cols: list[list[float]] = [[] for _ in header]
    for ln, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise ScenarioError(field, f"{path}: line {ln} has {len(r)} columns, header has {len(header)}")
        for j, v in enumerate(r):
            try:
                cols[j].append(float(v))
            except ValueError:
                raise ScenarioError(field, f"{path}: line {ln}, column {header[j]!r}: {v!r} is not a number") from None
    return cols[0], {h: c for h, c in zip(header[1:], cols[1:], strict=True)}


def _inline_table_files(data: dict[str, Any], base_dir: Path | None) -> None:
    """Read the CSV files of tables (reference, disturbance.table) into ``data`` before validation."""
    ref = data.get("reference")
    dist = data.get("disturbance")
    for obj, field in ((ref if isinstance(ref, dict) and ref.get("kind") == "table" else None, "reference"),
                       (dist.get("table") if isinstance(dist, dict) else None, "disturbance.table")):
        if not isinstance(obj, dict) or obj.get("file") is None:
            continue
        if not isinstance(obj["file"], str) or not obj["file"]:
            raise ScenarioError(f"{field}.file", "must be a file path (string)")
        if obj.get("t") is not None or obj.get("values") is not None:
            raise ScenarioError(f"{field}.file", "give either file or t/values, not both")
        p = Path(obj["file"])
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        obj["t"], obj["values"] = _read_csv_table(p, f"{field}.file")
        del obj["file"]


def _check_tables(sc: Scenario) -> None:
    for obj, field in ((sc.reference, "reference"), (sc.disturbance.table, "disturbance.table")):
        if obj is None or not hasattr(obj, "file") or (field == "reference" and obj.kind != "table"):
            continue
        if obj.t is None or obj.values is None:
            raise ScenarioError(field, "a table needs t and values (or file)")
        t = obj.t
        if len(t) < 2:
            raise ScenarioError(f"{field}.t", "needs at least 2 samples")
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                raise ScenarioError(f"{field}.t", f"times must be strictly increasing (t[{i}] = {t[i]} "
                                    f"after t[{i - 1}] = {t[i - 1]})")
        for k, v in obj.values.items():
            if len(v) != len(t):
                raise ScenarioError(f"{field}.values.{k}", f"has {len(v)} samples, t has {len(t)}")


def load_scenario(name_or_path: str | Path | dict[str, Any] | Scenario,
                  overrides: dict[str, Any] | None = None) -> Scenario:
    """Load a scenario from a built-in id, a TOML/YAML file or plain data, with overrides.

    ``overrides`` maps dotted paths to values, e.g. ``{"timing.duration": 50}``.
    """
    base_dir = None
    if isinstance(name_or_path, Scenario):
        data = name_or_path.to_dict()
    elif isinstance(name_or_path, dict):
        data = name_or_path
    else:
        p = Path(name_or_path)
        bp = builtin_path(str(name_or_path))
        if p.suffix.lower() in (".toml", ".yaml", ".yml", ".json") or p.exists():
            if not p.exists():
                raise ScenarioError("file", f"cannot read {p}: no such file")
            data = _read_file(p)
            base_dir = p.resolve().parent
        elif bp is not None:
            data = _read_file(bp)
            base_dir = bp.parent
        elif builtin_study_path(str(name_or_path)) is not None:
            raise ScenarioError("scenario", f"{name_or_path!r} is a study; use load_study or a variant id "
                                "STUDY.VARIANT")
        elif "." in str(name_or_path) and builtin_study_path(str(name_or_path).split(".", 1)[0]) is not None:
            study, variant = str(name_or_path).split(".", 1)
            for sc in load_study(study, overrides, variant=variant):
                return sc
            names = ", ".join(v.name for v in study_info(study).variants)
            raise ScenarioError("scenario", f"study {study!r} has no variant {variant!r}; allowed: {names}")
        else:
            raise ScenarioError(
                "scenario", f"{str(name_or_path)!r} is neither a file nor a built-in id (see 'marinesmc list')"
            )
    return scenario_from_dict(resolve(data, overrides), base_dir)


def load_study(name_or_path: str | Path, overrides: dict[str, Any] | None = None,
               variant: str | None = None) -> list[Scenario]:
    """The scenarios of a study: its base with each variant's overrides (then ``overrides``); with
    ``variant`` only that one (so that ``overrides`` need only fit it)."""
    p = Path(name_or_path)
    if p.suffix.lower() in (".toml", ".yaml", ".yml", ".json") or p.exists():
        if not p.exists():
            raise ScenarioError("file", f"cannot read {p}: no such file")
        data, base_dir = _read_file(p), p.resolve().parent
    else:
        bp = builtin_study_path(str(name_or_path))
        if bp is None:
            raise ScenarioError("study", f"{str(name_or_path)!r} is neither a file nor a built-in study id")
        data, base_dir = _read_file(bp), bp.parent
    try:
        st = Study.model_validate(data)
    except ValidationError as exc:
        raise _validation_error(exc, Study) from None
    if isinstance(st.base, str):
        bpath = base_dir / st.base
        base = _read_file(bpath) if bpath.exists() else load_scenario(st.base).to_dict()
    else:
        base = st.base
    mc = st.monte_carlo
    points = sweep_points(st)
    n_runs = len(st.variants) * len(points) * (mc.runs if mc is not None else 1)
    if n_runs > MAX_STUDY_RUNS:
        raise ScenarioError("sweep", f"the study expands to {n_runs} runs (variants x sweep points x Monte Carlo "
                            f"runs); at most {MAX_STUDY_RUNS}")
    draws = monte_carlo_draws(mc) if mc is not None else [None]
    width = len(str(len(draws) - 1))

    def overlaps(a: str, b: str) -> bool:  # one path sets (part of) the other
        return a == b or a.startswith(b + ".") or b.startswith(a + ".")

    for k in st.sweep:  # a swept value that something else overrides would be a wrong label
        for where, keys in (("monte_carlo.vary", mc.vary if mc is not None else {}), ("set", st.set),
                            *((f"variants.{v.name}.set", v.set) for v in st.variants), ("overrides", overrides or {})):
            hit = next((o for o in keys if overlaps(k, o)), None)
            if hit is not None:
                raise ScenarioError(f"sweep.{k}", f"is also set by {where} ({hit}): a run would not have the "
                                    "value its name and options.sweep give")
    out = []
    names = set()
    for v in st.variants:
        if v.name in names:
            raise ScenarioError("variants.name", f"duplicate variant name {v.name!r}")
        names.add(v.name)
        for (p_i, (tag, point)), (i, draw) in itertools.product(enumerate(points), enumerate(draws)):
            vname = v.name + (f"-{tag}" if tag else "") + ("" if draw is None else f"-mc{i:0{width}d}")
            if variant is not None and vname != variant:
                continue
            user = dict(overrides or {})
            name = user.pop("name", None)
            layers: dict[str, Any] = {}  # later layers win, and come later (output.every after output.rate_hz)
            for layer in (st.set, v.set, point, draw or {}, user):
                for k, val in layer.items():
                    layers.pop(k, None)
                    layers[k] = val
            d = resolve(base, layers)
            d["name"] = f"{st.name}.{vname}" if name is None else name
            d["study"] = st.name
            d["variant"] = vname
            if v.description:
                d["description"] = v.description
            if st.paper and not d.get("paper"):
                d["paper"] = st.paper
            if tag:
                d["options"] = {**(d.get("options") or {}), "sweep": {
                    "variant": v.name, "point": point, "index": p_i, "points": len(points), "tag": tag,
                    "axes": {k: sweep_values(st, k) for k in st.sweep}, "metric": st.sweep_metric,
                    "log_axes": [k for k, ax in st.sweep.items() if isinstance(ax, SweepRange) and ax.logspace]}}
            if draw is not None:
                d["options"] = {**(d.get("options") or {}), "monte_carlo": {
                    "variant": v.name, "run": i, "runs": len(draws), "seed": mc.seed, "reseed": mc.reseed,
                    "draw": draw, "vary": {k: dist.model_dump(exclude_none=True) for k, dist in mc.vary.items()}}}
            out.append(scenario_from_dict(d, base_dir))
    return out


def load_runs(ident: str | Path, overrides: dict[str, Any] | None = None) -> list[Scenario] | None:
    """The scenarios an id names: every run of a built-in study, a built-in scenario, or a study or scenario
    file of the user's (a file with ``variants`` is a study); None where it names none of them."""

    t = str(ident)
    if builtin_study_path(t) is not None:
        return load_study(t, overrides)
    if builtin_path(t) is not None:
        return [load_scenario(t, overrides)]
    p = Path(t)
    if p.is_file():
        data = _read_file(p)
        return load_study(p, overrides) if isinstance(data, dict) and "variants" in data else \
            [load_scenario(p, overrides)]
    return None


def sweep_values(st: Study, key: str) -> list[Any]:
    """The values of one sweep axis of a study."""
    ax = st.sweep[key]
    return list(ax) if isinstance(ax, list) else ax.values()


def _sweep_label(v: Any) -> str:
    """A swept value as it appears in a run name (letters, digits and . _ + - only)."""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, int | float):
        return f"{v:.6g}"
    text = v if isinstance(v, str) else json.dumps(v, sort_keys=True, separators=(",", ":"))
    return "".join(c if c.isalnum() or c in "._+-" else "_" for c in text)[:40] or "_"


def sweep_points(st: Study) -> list[tuple[str, dict[str, Any]]]:
    """The points of a study's grid sweep in order (the last axis fastest): (name tag, dotted overrides).
    Without a sweep: one point, ("", {}). The tag names each axis by its last parts, as few as tell the axes
    apart (``kp.x=20,kd.x=5``); values that would print alike are numbered instead."""
    if not st.sweep:
        return [("", {})]
    keys = list(st.sweep)
    depth = max(len(k.split(".")) for k in keys)
    for n in range(min(2, depth), depth + 1):  # the same number of trailing parts (at least 2) for every axis,
        # the fewest that tell the axes apart
        short = {k: ".".join(k.split(".")[-n:]) for k in keys}
        if len(set(short.values())) == len(keys):
            break
    axes = []
    for k in keys:
        vals = sweep_values(st, k)
        labels = [_sweep_label(v) for v in vals]
        if len(set(labels)) < len(labels):  # e.g. 0.1000001 and 0.1000002: name them by index
            labels = [f"i{j}" for j in range(len(vals))]
        axes.append(list(zip(labels, vals, strict=True)))
    out = []
    for combo in itertools.product(*axes):
        tag = ",".join(f"{short[k]}={lab}" for k, (lab, _) in zip(keys, combo, strict=True))
        out.append((tag, {k: v for k, (_, v) in zip(keys, combo, strict=True)}))
    return out


def study_info(name: str) -> Study:
    bp = builtin_study_path(name)
    if bp is None:
        raise ScenarioError("study", f"{name!r} is not a built-in study")
    return Study.model_validate(_read_file(bp))


def parse_set(items: list[str]) -> dict[str, Any]:
    """Parse CLI ``--set key=value`` items; values are TOML literals, else plain strings."""
    out: dict[str, Any] = {}
    for item in items:
        if "\n" in item or "\r" in item:
            raise ScenarioError("--set", f"one key=value per --set, without line breaks; got {item[:60]!r}")
        if "=" not in item:
            raise ScenarioError("--set", f"expected key=value, got {item!r}")
        key, raw = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ScenarioError("--set", f"empty key in {item!r}")
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
        except (ValueError, RecursionError):  # an integer of thousands of digits, deep nesting
            raise ScenarioError(key, f"cannot read the value {raw[:40]!r}...") from None
        check_depth(value, key)
        out[key] = value
    for a, b in _REPLACES.items():  # one of a pair per command line: the later would silently win
        if ".".join(a) in out and ".".join(b) in out:
            raise ScenarioError("--set", f"give {'.'.join(a)} or {'.'.join(b)}, not both")
    return out
