"""Actuator and sensor faults: timed events of a scenario (``[[faults]]`` tables), precomputed into
arrays and applied inside the compiled loop (:func:`marinesmc.sim.loop.run_loop`).

Every event has a ``kind``, a ``start`` time (s) and an ``end`` time (s, default: the end of the run);
it is active at the control instants t_k = k Tc with start <= t_k < end. Kinds:

Actuators (the plant side only: the controller's command ``tau_cmd`` is logged as asked; the
delivered input shows the fault). With a thruster chain (``actuators.thrusters``) the target is
``thruster``: an index (0-based, ``0`` is ``T1``) or a name (``"T3"``), or a list of them; the fault acts
on the static thrust of that thruster (N) after allocation, saturation, PWM and dead zones, and
before the thruster lag if any. Without a thruster chain the same kinds act on an input
``channel`` (a name from the vehicle's inputs, e.g. ``"X"`` or ``"N"``, or, where the inputs are one per
DOF, the DOF's name, e.g. ``"x"`` or ``"psi"``; or a list): the
"thruster-equivalent channel faults", on the input after the actuation delay line and before the
actuator lag and rate limit.

* ``thruster_loss``: delivers 0.
* ``thruster_efficiency``: delivers ``factor`` (in [0, 1]) times the commanded value.
* ``thruster_stuck``: delivers the value it had at the control instant before the fault starts (0
  if the fault starts at t = 0), or ``value`` (N for a thruster, units of the input channel).
* ``thruster_reversed``: delivers minus the commanded value.

Sensors, on the measured channels ``channels`` (``"eta.x"``, ``"nu.u"``, ...: ``eta`` or ``nu`` and a
DOF or velocity name; one or several), applied to the raw measurement (after the sensor noise,
before dropouts and the delay line, so a measurement delay also delays the fault):

* ``sensor_bias``: adds ``bias`` (units of the channel; one value or one per channel).
* ``sensor_drift``: adds ``rate`` * (t - start) (units of the channel per second).
* ``sensor_freeze``: holds the channel's last measurement before the fault starts.
* ``sensor_outliers``: adds, independently per sample and channel with probability
  ``probability``, a spike of +-``magnitude`` (random sign).
* ``delay_jitter``: each control sample of the signals ``signals`` (``eta``, ``nu``) gets an extra
  delay drawn uniformly from the whole samples between ``min_delay`` and ``max_delay`` (s, rounded
  to control periods; ``min_delay`` may be negative; the total delay never drops below 0). The delay
  lines are lengthened by the largest extra delay.

The command link:

* ``command_loss``: the commands sent while the link is lost do not arrive; the plant side keeps
  the last command it received (zero if none) or, with ``fail_safe_after = T`` (s), drops to zero
  once the loss has lasted T s.

Several events may overlap, also on one target: they apply in the order of the list (e.g. a bias on
top of a drift; a freeze holds what the events before it produced).

Random events (outliers, jitter) draw from child ``3 + j`` of ``SeedSequence(seed)`` (j: the event's
index; children 0-2 are the sensor noise and dropouts), with ``seed`` the event's own ``seed`` if given,
else the scenario seed: reruns are bit-identical.

Logging: a Result holds one 0/1 series per event in ``Result.faults`` (key: the event's ``name``,
default ``"<index>-<kind>"``; Parquet columns ``faults.<name>``), and the resolved schedule in
``provenance["faults"]``. With thruster faults the internals also hold, per thruster, the chain's
commanded thrust ``thruster.thrust_cmd.<T>`` and the delivered thrust ``thruster.thrust.<T>`` (N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

import numpy as np
from numba import njit, types
from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator

from marinesmc.errors import ScenarioError, validation_error
from marinesmc.sections import Section, Unit
from marinesmc.stages.thrusters import TP_HEAD, TP_NR

# ------------------------------------------------------------------------------ schema
Targets = int | str | list[int | str]


class _Fault(Section):
    # strict (no string or bool for a number) and frozen, as every scenario section

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")] | None = None
    """Label of the event in the logs (``faults.<name>``; letters, digits, ``_.-``); default ``"<index>-<kind>"``."""
    start: Annotated[float, Field(ge=0), Unit("s")]
    """Time the fault starts (inclusive, at the first control instant at or after it)."""
    end: Annotated[float | None, Unit("s")] = None
    """Time the fault ends (exclusive); default: the end of the run."""

    @field_validator("end")
    @classmethod
    def _end_after_start(cls, v: float | None, info: ValidationInfo) -> float | None:
        start = info.data.get("start")
        if v is not None and start is not None and not v > start:
            raise ValueError(f"must be after start (start = {start:g} s)")
        return v


class ActuatorFault(_Fault):
    """Base of an actuator fault event: active for start <= t_k < end (s) on one or more thrusters (static
    thrust, N, with ``actuators.thrusters``) or plant input channels (the channel's unit) otherwise."""

    thruster: Annotated[Targets | None, Unit("1")] = None
    """Target thruster(s) with a thruster chain: an index (0-based, 0 is T1), a name (``"T1"``) or a list of them."""
    channel: str | list[str] | None = None
    """Target input channel(s) without a thruster chain: an input name (``"X"``, ``"N"``; or the DOF's name,
    ``"x"``, ``"psi"``, where the inputs are one per DOF), or a list of them."""

    @model_validator(mode="after")
    def _one_target(self) -> ActuatorFault:
        if (self.thruster is None) == (self.channel is None):
            raise ValueError("give exactly one of thruster (with actuators.thrusters) or channel (an input "
                             "channel name)")
        if self.thruster == [] or self.channel == []:  # a fault on nothing would silently do nothing
            raise ValueError("thruster / channel: give at least one target")
        return self


class ThrusterLoss(ActuatorFault):
    """The thruster (or input channel) delivers nothing."""

    kind: Literal["thruster_loss"]
    """Selects this fault: ``"thruster_loss"``, the target delivers 0."""


class ThrusterEfficiency(ActuatorFault):
    """The thruster (or channel) delivers ``factor`` times its command."""

    kind: Literal["thruster_efficiency"]
    """Selects this fault: ``"thruster_efficiency"``, the target delivers ``factor`` times its command."""
    factor: Annotated[float, Unit("1")]
    """Fraction of the commanded value that the target delivers, in [0, 1]."""

    @field_validator("factor")
    @classmethod
    def _unit(cls, v: float) -> float:
        if not 0.0 <= v <= 1.0:
            raise ValueError("must be in [0, 1] (the fraction of the commanded thrust delivered)")
        return v


class ThrusterStuck(ActuatorFault):
    """The thruster (or channel) is stuck at its value before the fault, or at ``value`` (N or input units)."""

    kind: Literal["thruster_stuck"]
    """Selects this fault: ``"thruster_stuck"``, the target holds a fixed value."""
    value: Annotated[float | None, Unit("{input}")] = None
    """Value the target is stuck at (a thruster's static thrust in N, else the input channel's unit); default: its
    value at the control instant before the fault starts (0 if it starts at t = 0)."""


class ThrusterReversed(ActuatorFault):
    """The thruster (or channel) delivers minus its command (wired backwards)."""

    kind: Literal["thruster_reversed"]
    """Selects this fault: ``"thruster_reversed"``, the target delivers minus its command."""


class SensorFault(_Fault):
    """Base of a sensor fault event: active for start <= t_k < end (s) on the raw measurement of the named
    ``eta``/``nu`` channels (after the sensor noise, before dropouts and the delay line)."""

    channels: str | list[str]
    """Measured channel(s): ``"eta.<dof>"`` (earth-frame pose, e.g. ``"eta.x"``) or ``"nu.<velocity>"``
    (body-frame velocity, e.g. ``"nu.u"``); one name or a list."""


Values = float | list[float]


class SensorBias(SensorFault):
    """Sensor bias: adds ``bias`` (m, rad, m/s or rad/s, the channel's unit) to the measured channels."""

    kind: Literal["sensor_bias"]
    """Selects this fault: ``"sensor_bias"``, a constant offset on the measurement."""
    bias: Annotated[Values, Unit("{dof} | {vel}")]
    """Offset added to each measured channel, in its unit (the DOF's pose unit for eta, velocity unit for nu); one
    value or one per channel."""


class SensorDrift(SensorFault):
    """Sensor drift: adds ``rate`` * (t - start) (the channel's unit per second) to the measured channels."""

    kind: Literal["sensor_drift"]
    """Selects this fault: ``"sensor_drift"``, an offset growing linearly from the fault's start."""
    rate: Annotated[Values, Unit("{dof}/s | {vel}/s")]
    """Drift rate of each measured channel, in its unit per second (pose unit for eta, velocity unit for nu); one
    value or one per channel."""


class SensorFreeze(SensorFault):
    """Frozen sensor: the channels hold their last measurement from before the fault starts."""

    kind: Literal["sensor_freeze"]
    """Selects this fault: ``"sensor_freeze"``, the channels hold their last measurement before the start."""


class SensorOutliers(SensorFault):
    """Outliers: per control sample and channel, with ``probability``, a spike of +-``magnitude`` (the
    channel's unit, random sign) is added to the measurement."""

    kind: Literal["sensor_outliers"]
    """Selects this fault: ``"sensor_outliers"``, random spikes on the measurement."""
    probability: Annotated[float, Field(gt=0, le=1), Unit("1")]
    """Probability of a spike per control sample and channel, drawn independently."""
    magnitude: Annotated[Values, Unit("{dof} | {vel}")]
    """Spike size (> 0), added with a random sign, in the channel's unit (pose unit for eta, velocity unit for
    nu); one value or one per channel."""
    seed: Annotated[Annotated[int, Field(ge=0)] | None, Unit("1")] = None
    """Seed of the spikes' random stream (child 3 + event index of its SeedSequence); default: the scenario seed."""


class DelayJitter(_Fault):
    """Delay jitter: each control sample of ``signals`` (eta, nu) gets an extra delay drawn uniformly from the
    whole control periods between ``min_delay`` and ``max_delay`` (s); the total delay stays >= 0."""

    kind: Literal["delay_jitter"]
    """Selects this fault: ``"delay_jitter"``, a random extra measurement delay per control sample."""
    max_delay: Annotated[float, Field(ge=0), Unit("s")]
    """Largest extra delay, rounded to whole control periods."""
    min_delay: Annotated[float, Unit("s")] = 0.0
    """Smallest extra delay, rounded to whole control periods; negative shortens the nominal sensor delay (the
    total never drops below 0)."""
    signals: Annotated[list[Literal["eta", "nu"]], Field(min_length=1)] = ["eta", "nu"]
    """Measurements that get the jitter: ``"eta"`` the pose, ``"nu"`` the velocity (both draw the same delay)."""
    seed: Annotated[Annotated[int, Field(ge=0)] | None, Unit("1")] = None
    """Seed of the delays' random stream (child 3 + event index of its SeedSequence); default: the scenario seed."""

    @model_validator(mode="after")
    def _order(self) -> DelayJitter:
        if not self.min_delay <= self.max_delay:
            raise ValueError(f"min_delay ({self.min_delay:g} s) must not exceed max_delay ({self.max_delay:g} s)")
        return self


class CommandLoss(_Fault):
    """Command-link loss: commands sent while it is active do not arrive; the plant keeps the last one it
    received (zero if none), or drops to zero after ``fail_safe_after`` (s) of loss."""

    kind: Literal["command_loss"]
    """Selects this fault: ``"command_loss"``, commands sent during it do not reach the plant."""
    fail_safe_after: Annotated[Annotated[float, Field(ge=0)] | None, Unit("s")] = None
    """Drop the held command to zero once the loss has lasted this long (rounded to control periods); default:
    hold it."""


FAULT_MODELS: dict[str, type[_Fault]] = {
    m.model_fields["kind"].annotation.__args__[0]: m  # type: ignore[union-attr]
    for m in (ThrusterLoss, ThrusterEfficiency, ThrusterStuck, ThrusterReversed, SensorBias, SensorDrift,
              SensorFreeze, SensorOutliers, DelayJitter, CommandLoss)
}

FaultSpec = Annotated[
    ThrusterLoss | ThrusterEfficiency | ThrusterStuck | ThrusterReversed | SensorBias | SensorDrift | SensorFreeze
    | SensorOutliers | DelayJitter | CommandLoss, Field(discriminator="kind")
]


def validate_faults(v: Any) -> list[Any]:
    """The ``faults`` list from plain data, each event validated by the model of its ``kind``; errors
    name the field as ``faults.<i>.<field>`` (one line). Validated events pass through unchanged."""
    if v is None:
        return []
    if not isinstance(v, list):
        raise ScenarioError("faults", f"must be a list of [[faults]] tables (got {type(v).__name__})")
    allowed = ", ".join(FAULT_MODELS)
    out: list[Any] = []
    names: set[str] = set()
    for i, ev in enumerate(v):
        if isinstance(ev, _Fault):
            spec = ev
        else:
            if not isinstance(ev, dict):
                raise ScenarioError(f"faults.{i}", f"must be a table with a kind (got {type(ev).__name__})")
            if "kind" not in ev:
                raise ScenarioError(f"faults.{i}.kind", f"required field is missing; allowed: {allowed}")
            model = FAULT_MODELS.get(ev["kind"]) if isinstance(ev["kind"], str) else None
            if model is None:
                raise ScenarioError(f"faults.{i}.kind", f"unknown fault kind {ev['kind']!r}; allowed: {allowed}")
            try:
                spec = model.model_validate(ev)
            except ValidationError as exc:
                err = validation_error(exc, model)
                raise ScenarioError(f"faults.{i}" if err.field == "scenario" else f"faults.{i}.{err.field}",
                                    err.message) from None
        label = event_name(spec, i)
        if label in names:
            raise ScenarioError(f"faults.{i}.name", f"duplicate fault name {label!r}")
        names.add(label)
        out.append(spec)
    return out


def event_name(spec: Any, i: int) -> str:
    """The label of event ``i`` in the logs: its ``name`` or ``"<i>-<kind>"``."""
    return spec.name if spec.name else f"{i}-{spec.kind}"


# ------------------------------------------------------------------------------ packed rows
# one row per (event, target): [kind, k_on, k_off, target, p1, p2, p3, random column, event index]
F_THR_LOSS = 1
F_THR_EFF = 2
F_THR_STUCK = 3
F_THR_REV = 4
F_BIAS = 11
F_DRIFT = 12
F_FREEZE = 13
F_OUTLIERS = 14
F_JITTER = 20
F_CMD_LOSS = 30
FP_COLS = 9
FAULT_CODES = {"thruster_loss": F_THR_LOSS, "thruster_efficiency": F_THR_EFF, "thruster_stuck": F_THR_STUCK,
          "thruster_reversed": F_THR_REV, "sensor_bias": F_BIAS, "sensor_drift": F_DRIFT,
          "sensor_freeze": F_FREEZE, "sensor_outliers": F_OUTLIERS, "delay_jitter": F_JITTER,
          "command_loss": F_CMD_LOSS}


@dataclass
class CompiledFaults:
    """The loop's fault arrays (see :mod:`marinesmc.sim.loop`, group ``Faults``) and what the logs need."""

    #: (rows, FP_COLS) packed rows, see above (empty: no fault)
    fp: np.ndarray
    #: (rows, width) per-row state: held values (freeze, stuck, command loss)
    fs: np.ndarray
    #: (n_steps + 1, columns) precomputed random draws (spikes; extra delays in samples); (0, 0) if none
    rnd: np.ndarray
    #: per event: (label, k_on, k_off)
    windows: list[tuple[str, int, int]] = field(default_factory=list)
    #: the resolved schedule (provenance)
    schedule: list[dict[str, Any]] = field(default_factory=list)
    #: extra delay-line length (samples) for eta and nu
    extra_eta: int = 0
    extra_nu: int = 0
    #: a sensor fault or jitter: the measurement differs from the state, so it is logged
    sensors: bool = False
    #: a thruster fault: log commanded and delivered thrust per thruster
    log_thrust: bool = False

    def flags(self, n_rows: int, log_every: int) -> dict[str, np.ndarray]:
        """Per event a 0/1 (uint8) series over the logged samples: 1 where the fault is active."""
        k = np.arange(n_rows, dtype=np.int64) * log_every
        return {lab: ((k >= k0) & (k < k1)).astype(np.uint8) for lab, k0, k1 in self.windows}


def no_faults(n_u: int) -> CompiledFaults:
    """Empty fault arrays for a run without fault events (``n_u``: the number of plant inputs)."""
    return CompiledFaults(fp=np.zeros((0, FP_COLS)), fs=np.zeros((0, max(n_u, 1))), rnd=np.zeros((0, 0)))


def _k(t: float, Tc: float) -> int:
    """First control step k with k Tc >= t."""
    return int(math.ceil(t / Tc - 1e-9))


def _list(v: Any) -> list:
    return list(v) if isinstance(v, list) else [v]


def _per_channel(v: Any, m: int, field_: str) -> list[float]:
    vals = _list(v)
    if len(vals) == 1:
        return vals * m
    if len(vals) != m:
        raise ScenarioError(field_, f"needs one value or one per channel ({m}), got {len(vals)}")
    return [float(x) for x in vals]


def compile_faults(specs: list[Any], *, dof: tuple[str, ...], vel: tuple[str, ...], inputs: tuple[str, ...],
                   thruster_names: list[str], n_steps: int, Tc: float, seed: int, delay_eta: int,
                   delay_nu: int) -> CompiledFaults:
    """Resolve the fault events against the vehicle (names to indices, times to control steps,
    random draws) into the loop's arrays; raises ScenarioError on a target the vehicle lacks."""
    n_u = len(inputs)
    if not specs:
        return no_faults(n_u)
    rows: list[list[float]] = []
    rnd_cols: list[np.ndarray] = []
    out = no_faults(n_u)
    duration = n_steps * Tc
    meas = [f"eta.{d}" for d in dof] + [f"nu.{v}" for v in vel]
    thr_allowed = (f"{', '.join(thruster_names)} (or index 0..{len(thruster_names) - 1})"
                   if thruster_names else "")
    for j, sp in enumerate(specs):
        f = f"faults.{j}"
        if sp.start > duration:
            raise ScenarioError(f"{f}.start", f"after the end of the run ({duration:g} s) (got {sp.start!r})")
        k_on = _k(sp.start, Tc)
        k_off = n_steps + 1 if sp.end is None else _k(sp.end, Tc)
        label = event_name(sp, j)
        code = FAULT_CODES[sp.kind]
        entry: dict[str, Any] = {"name": label, **sp.model_dump(mode="json", exclude_none=True),
                                 "k_on": k_on, "k_off": k_off, "t_on": k_on * Tc, "t_off": k_off * Tc}

        def row(target: int, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, rc: int = -1,
                _h: tuple = (code, k_on, k_off, j)) -> None:
            c_, k0, k1, j_ = _h
            rows.append([float(c_), float(k0), float(k1), float(target), p1, p2, p3, float(rc), float(j_)])

        if code <= F_THR_REV:
            if sp.thruster is not None:
                if not thruster_names:
                    raise ScenarioError(f"{f}.thruster", "the vehicle has no thruster chain (actuators.thrusters); "
                                        f"give channel, one of {', '.join(inputs)}")
                idx = []
                for t in _list(sp.thruster):
                    if isinstance(t, int) and 0 <= t < len(thruster_names):
                        idx.append(t)
                    elif isinstance(t, str) and t in thruster_names:
                        idx.append(thruster_names.index(t))
                    else:
                        raise ScenarioError(f"{f}.thruster", f"unknown thruster {t!r}; allowed: {thr_allowed}")
                entry["targets"] = [thruster_names[i] for i in idx]
                out.log_thrust = True
            else:
                if thruster_names:
                    raise ScenarioError(f"{f}.channel", "the vehicle has a thruster chain: give thruster, one of "
                                        f"{thr_allowed}")
                idx = []
                alias = len(inputs) == len(dof)  # inputs one per DOF: the DOF's name also names its input
                for c in _list(sp.channel):
                    if c in inputs:
                        idx.append(inputs.index(c))
                    elif alias and c in dof:
                        idx.append(dof.index(c))
                    else:
                        raise ScenarioError(f"{f}.channel", f"unknown input channel {c!r}; allowed: "
                                            f"{', '.join(inputs)}" + (f" (or {', '.join(dof)})" if alias else ""))
                entry["targets"] = [inputs[i] for i in idx]
            if len(set(idx)) != len(idx):
                raise ScenarioError(f"{f}.{'thruster' if sp.thruster is not None else 'channel'}",
                                    "names the same target twice")
            for i in idx:
                if code == F_THR_EFF:
                    row(i, sp.factor)
                elif code == F_THR_STUCK:
                    row(i, 0.0 if sp.value is None else sp.value, 0.0 if sp.value is None else 1.0)
                else:
                    row(i)
        elif code in (F_BIAS, F_DRIFT, F_FREEZE, F_OUTLIERS):
            chans = _list(sp.channels)
            idx = []
            for c in chans:
                if c not in meas:
                    raise ScenarioError(f"{f}.channels", f"unknown measured channel {c!r}; allowed: "
                                        f"{', '.join(meas)}")
                idx.append(meas.index(c))
            if len(set(idx)) != len(idx):
                raise ScenarioError(f"{f}.channels", "names the same channel twice")
            entry["targets"] = [meas[i] for i in idx]
            m = len(idx)
            if code == F_BIAS:
                for i, b in zip(idx, _per_channel(sp.bias, m, f"{f}.bias"), strict=True):
                    row(i, b)
            elif code == F_DRIFT:
                for i, r in zip(idx, _per_channel(sp.rate, m, f"{f}.rate"), strict=True):
                    row(i, r, sp.start)
            elif code == F_FREEZE:
                for i in idx:
                    row(i)
            else:
                mags = _per_channel(sp.magnitude, m, f"{f}.magnitude")
                if any(not x > 0 for x in mags):
                    raise ScenarioError(f"{f}.magnitude", "must be > 0")
                rng = _rng(sp.seed if sp.seed is not None else seed, j)
                hit = rng.random((n_steps + 1, m)) < sp.probability
                sign = np.where(rng.random((n_steps + 1, m)) < 0.5, -1.0, 1.0)
                spikes = hit * sign * np.asarray(mags)
                for c, i in enumerate(idx):
                    row(i, rc=len(rnd_cols))
                    rnd_cols.append(spikes[:, c])
            out.sensors = True
        elif code == F_JITTER:
            lo, hi = int(round(sp.min_delay / Tc)), int(round(sp.max_delay / Tc))
            rng = _rng(sp.seed if sp.seed is not None else seed, j)
            extra = rng.integers(lo, hi + 1, size=n_steps + 1).astype(np.float64)
            target = (1 if "eta" in sp.signals else 0) + (2 if "nu" in sp.signals else 0)
            row(target, float(delay_eta), float(delay_nu), rc=len(rnd_cols))
            rnd_cols.append(extra)
            entry.update({"min_samples": lo, "max_samples": hi})
            if "eta" in sp.signals:
                out.extra_eta += max(hi, 0)
            if "nu" in sp.signals:
                out.extra_nu += max(hi, 0)
            out.sensors = True
        else:  # command loss
            k_fs = -1.0 if sp.fail_safe_after is None else float(k_on + int(round(sp.fail_safe_after / Tc)))
            row(-1, k_fs)
            if k_fs >= 0:
                entry["k_fail_safe"] = int(k_fs)
        out.windows.append((label, k_on, k_off))
        out.schedule.append(entry)
    out.fp = np.ascontiguousarray(np.array(rows, dtype=np.float64).reshape(-1, FP_COLS))
    out.fs = np.zeros((out.fp.shape[0], max(n_u, 1)))
    if rnd_cols:
        out.rnd = np.ascontiguousarray(np.column_stack(rnd_cols))
    return out


def _rng(seed: int, j: int) -> np.random.Generator:
    """Child 3 + j of SeedSequence(seed) (children 0-2: noise of eta, of nu, dropouts; see simulate.build)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(3 + j,)))


# ------------------------------------------------------------------------------ kernels
@njit(cache=True, _nrt=False)
def fault_flags(fp):
    """(sensor faults, delay jitter, command loss, actuator faults) present among the rows."""
    s = False
    jt = False
    c = False
    a = False
    for r in range(fp.shape[0]):
        kind = int(fp[r, 0])
        if kind <= F_THR_REV:
            a = True
        elif kind < F_JITTER:
            s = True
        elif kind == F_JITTER:
            jt = True
        else:
            c = True
    return s, jt, c, a


@njit(cache=True, _nrt=False)
def sensor_faults(k, t, fp, fs, rnd, eta_m, nu_m):
    """Apply the active sensor faults to the raw measurement (eta_m earth frame, nu_m body frame) of
    control step k at time t (s); freeze rows track the last healthy value while inactive."""
    n = eta_m.shape[0]
    for r in range(fp.shape[0]):
        kind = int(fp[r, 0])
        if kind < F_BIAS or kind > F_OUTLIERS:
            continue
        c = int(fp[r, 3])
        v = eta_m[c] if c < n else nu_m[c - n]
        active = fp[r, 1] <= k < fp[r, 2]
        if kind == F_FREEZE:
            if active and k > 0:
                v = fs[r, 0]
            else:
                fs[r, 0] = v
        elif active:
            if kind == F_BIAS:
                v += fp[r, 4]
            elif kind == F_DRIFT:
                v += fp[r, 4] * (t - fp[r, 5])
            else:
                v += rnd[k, int(fp[r, 7])]
        if c < n:
            eta_m[c] = v
        else:
            nu_m[c - n] = v


@njit(cache=True, _nrt=False)
def jitter_read(k, fp, rnd, D_eta, D_nu):
    """Read positions of the eta and nu delay lines (lengths D_eta, D_nu) at control step k: the
    nominal delay plus the active jitter rows' extra delays (total clipped to [0, length - 1])."""
    de = -1
    dn = -1
    for r in range(fp.shape[0]):
        if int(fp[r, 0]) != F_JITTER:
            continue
        if de < 0:
            de = int(fp[r, 4])
            dn = int(fp[r, 5])
        if fp[r, 1] <= k < fp[r, 2]:
            x = int(rnd[k, int(fp[r, 7])])
            tg = int(fp[r, 3])
            if tg & 1:
                de += x
            if tg & 2:
                dn += x
    de = min(max(de, 0), D_eta - 1)
    dn = min(max(dn, 0), D_nu - 1)
    return (k - de) % D_eta, (k - dn) % D_nu


@njit(cache=True, _nrt=False)
def command_faults(k, fp, fs, buf_u, row):
    """Command-loss rows on the command that reaches the plant side at control step k, row ``row`` of the
    actuation delay line ``buf_u`` (in place): while lost the last received command is held (zero from
    the fail-safe step on, if any)."""
    n_u = buf_u.shape[1]
    for r in range(fp.shape[0]):
        if int(fp[r, 0]) != F_CMD_LOSS:
            continue
        if fp[r, 1] <= k < fp[r, 2]:
            zero = fp[r, 4] >= 0.0 and k >= fp[r, 4]
            for i in range(n_u):
                buf_u[row, i] = 0.0 if zero else fs[r, i]
        else:
            for i in range(n_u):
                fs[r, i] = buf_u[row, i]


@njit(cache=True, _nrt=False)
def actuator_faults(k, fp, fs, f):
    """Thruster (or channel) rows on ``f`` at control step k, in place: f is the static thrust per
    thruster (N) or the input per channel; stuck rows track the last delivered value while inactive."""
    for r in range(fp.shape[0]):
        kind = int(fp[r, 0])
        if kind > F_THR_REV:
            continue
        j = int(fp[r, 3])
        if fp[r, 1] <= k < fp[r, 2]:
            if kind == F_THR_LOSS:
                f[j] = 0.0
            elif kind == F_THR_EFF:
                f[j] = fp[r, 4] * f[j]
            elif kind == F_THR_STUCK:
                f[j] = fp[r, 4] if fp[r, 5] != 0.0 else fs[r, 0]
            else:
                f[j] = -f[j]
        elif kind == F_THR_STUCK:
            fs[r, 0] = f[j]


@njit(cache=True, _nrt=False)
def thrust_wrench(tp, f, out):
    """out = T f: the body wrench (N, N m) of the thrusts f (N), summed in the order of
    :func:`marinesmc.stages.thrusters.thrusters_apply` (so an unchanged f gives the same bits)."""
    m = int(tp[0])
    nr = int(tp[TP_NR])
    oT = TP_HEAD
    for i in range(nr):
        out[i] = 0.0
    for j in range(m):
        for i in range(nr):
            out[i] += tp[oT + i * m + j] * f[j]


# ---- the loop's fault stages: function pointers of these signatures (marinesmc.sim.loop.run_loop), the kernels above
# where a scenario has faults of that kind, else the no-ops below (never called: the loop checks fault_flags), so a
# run without faults compiles none of them
_f8 = types.float64[::1]
_f8_2 = types.float64[:, ::1]
#: sensor_faults(k, t, fp, fs, rnd, eta_m, nu_m)
SENSOR_SIG = types.void(types.int64, types.float64, _f8_2, _f8_2, _f8_2, _f8, _f8)
#: command_faults(k, fp, fs, buf_u, row)
COMMAND_SIG = types.void(types.int64, _f8_2, _f8_2, _f8_2, types.int64)
#: actuator_faults(k, fp, fs, f)
ACTUATOR_SIG = types.void(types.int64, _f8_2, _f8_2, _f8)


@njit(cache=True, _nrt=False)
def sensor_faults_none(k, t, fp, fs, rnd, eta_m, nu_m):
    """No sensor faults: the loop's sensor-fault pointer where a scenario has none (never called)."""


@njit(cache=True, _nrt=False)
def command_faults_none(k, fp, fs, buf_u, row):
    """No command loss: the loop's command-fault pointer where a scenario has none (never called)."""


@njit(cache=True, _nrt=False)
def actuator_faults_none(k, fp, fs, f):
    """No actuator faults: the loop's actuator-fault pointer where a scenario has none (never called)."""
