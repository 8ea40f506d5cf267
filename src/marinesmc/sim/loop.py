"""The compiled closed loop.

A digital controller meets a continuous plant: at every control instant t_k = k*Tc the loop

1. logs the true state (every ``log_every``-th instant),
2. measures eta, nu (plus seeded noise; a lost sample repeats the previous one), passes them
   through per-signal delay lines (or, with
   ``vel_st`` non-empty, replaces nu by J^-1 times the difference of the delayed poses),
3. evaluates the reference (shifted by the potential field, if any), or with path-following guidance
   (see :mod:`marinesmc.stages.guidance`) the LOS references and the controller's path coordinates, asks the
   observer for its estimate, runs the controller,
4. saturates the input per channel, passes it through the actuation delay line, the optional
   first-order actuator lag (exact exponential update per plant step) and rate limit,
5. computes the deliverable input (the controller's model of its thruster chain, see
   :func:`marinesmc.stages.thrusters.deliverable`), tells the controller's feedback kernel and updates the
   observer with it,
6. integrates the plant with fixed-step RK4 over ``n_sub`` plant steps (dt = Tc/n_sub) with the
   input held (zero-order hold); the disturbance is evaluated at every RK4 stage.

Faults (see :mod:`marinesmc.stages.faults`) act on the raw measurement (step 2, before dropouts and the
delay lines; delay jitter moves the delay lines' read position), on the command that reaches the
plant side (command loss, step 4, before the actuation delay line) and on the delivered input (per
thruster after the thruster chain's static map, or per channel after the actuation delay line,
before lag and rate limit). Without faults each of these stages costs one check of a flag.

All state lives in arrays passed in, so a run can be split into chunks (progress bars) and a
user can drive the loop by hand. Nothing is allocated per step and the cost is linear in steps.

Status codes written to ``status[0]``: 0 ok, 1 non-finite state, 2 divergence (|x_i| above
``max_abs_state``), 3 singular attitude (theta reached or crossed +-pi/2), 4 non-finite control input.
On failure ``status[1]`` is the control step, ``fail[0]`` the time of the last good state and
``fail[1:]`` that state.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, types

from marinesmc.sim import _fcf
from marinesmc.stages import avoidance as _apf
from marinesmc.stages import faults as _faults
from marinesmc.stages import thrusters as _thr
from marinesmc.stages.disturbance import COS, FRAME_EARTH, dist_eval
from marinesmc.stages.faults import fault_flags, jitter_read, thrust_wrench
from marinesmc.stages.guidance import GUIDE_TYPE, LOG_STATE, guidance_log_ref
from marinesmc.stages.reference import ref_eval
from marinesmc.stages.thrusters import TP_LAG
from marinesmc.vehicles.base import KIN_TYPE, MODEL_TYPE, N_S, RK4_TYPE, S_XT, TRUTH_TYPE, jinv_mul

_fcf.install()  # calls with function-pointer arguments look their addresses up once

_f8 = types.float64[::1]
_f8_2 = types.float64[:, ::1]
_f8_3 = types.float64[:, :, ::1]
#: signature of the control update (see :mod:`marinesmc.sim.control`) that the loop calls at every control
#: instant: (t, Tc, ang, eta, nu, r, rd, rdd, cp, cs, op, os, u_lo, u_hi, u_cmd, u_sat, dhat, internals,
#: MX, VC, W, Ws, tc, tcx, u_lim, u_dlv, Wt) -> finite; one signature for every controller and observer
CONTROL_SIG = types.boolean(types.float64, types.float64, types.int64[::1], _f8, _f8, _f8, _f8, _f8, _f8, _f8,
                            _f8, _f8, _f8, _f8, _f8, _f8, _f8, _f8, _f8_3, _f8_2, _f8_2, _f8_2, _f8, _f8, _f8, _f8,
                            _f8_2)
CONTROL_TYPE = types.FunctionType(CONTROL_SIG)
#: the signatures of the loop's optional stages, in the order of its arguments: sensor faults, command loss,
#: actuator faults (marinesmc.stages.faults), the thruster chain and its lag (marinesmc.stages.thrusters), the
#: potential field (marinesmc.stages.avoidance). Each is a function pointer: the stage's kernel where the scenario
#: has it, else a no-op that is never called (see :func:`stages`), so the loop's own compile includes none of them
STAGE_SIGS = (_faults.SENSOR_SIG, _faults.COMMAND_SIG, _faults.ACTUATOR_SIG, _thr.APPLY_SIG, _thr.LAG_SIG,
              _apf.APF_SIG)
#: the function-pointer types of the loop's arguments, in order after k_start, k_stop: the control update,
#: the vehicle structure's four kernels (see marinesmc.vehicles.base), the guidance (marinesmc.stages.guidance) and
#: the optional stages (:data:`STAGE_SIGS`)
FUNCTION_TYPES = (CONTROL_TYPE, RK4_TYPE, MODEL_TYPE, KIN_TYPE, TRUTH_TYPE, GUIDE_TYPE,
                  *(types.FunctionType(sig) for sig in STAGE_SIGS))


#: (kernel, no-op) of every stage, in the order of :data:`STAGE_SIGS`
ALL_STAGES = ((_faults.sensor_faults, _faults.sensor_faults_none),
              (_faults.command_faults, _faults.command_faults_none),
              (_faults.actuator_faults, _faults.actuator_faults_none),
              (_thr.thrusters_apply, _thr.thrusters_none),
              (_thr.thruster_lag_output, _thr.thruster_lag_none),
              (_apf.apf_apply, _apf.apf_none))


def stages(fp: np.ndarray, tp: np.ndarray, ap: np.ndarray) -> tuple:
    """The loop's optional stages (dispatchers, in the order of :data:`STAGE_SIGS`) for fault rows ``fp``
    (marinesmc.stages.faults), thruster parameters ``tp`` (empty: no thruster chain) and potential-field parameters
    ``ap`` (empty: no avoidance): each stage's kernel where the scenario has it, else its no-op."""
    sensor, _, command, actuator = fault_flags.py_func(fp)
    n_thr = int(tp[0]) if tp.shape[0] > 0 else 0
    used = (sensor, command, actuator, n_thr > 0, n_thr > 0 and tp[TP_LAG] != 0.0, ap.shape[0] > 0)
    return tuple(kernel if u else noop for (kernel, noop), u in zip(ALL_STAGES, used, strict=True))


#: (id of a dispatcher, id of a signature) -> both objects, kept alive so that their ids are never reused
_READY: dict[tuple[int, int], tuple] = {}


def ensure_compiled(fn, sig) -> None:
    """Compile (or load from the cache) the dispatcher ``fn`` for ``sig`` once per process (numba's own
    check of an existing overload costs about 0.2 ms a call, paid by every run otherwise)."""
    hit = _READY.get((id(fn), id(sig)))
    if hit is None or hit[0] is not fn or hit[1] is not sig:
        fn.compile(sig)
        _READY[(id(fn), id(sig))] = (fn, sig)


def compile_stages(kernels: tuple) -> None:
    """Compile (or load from the cache) stage kernels for the loop's signatures (:data:`STAGE_SIGS`)."""
    for fn, sig in zip(kernels, STAGE_SIGS, strict=True):
        ensure_compiled(fn, sig)


# The loop's inputs, grouped by what they describe (plain named tuples of arrays and scalars).
#: n_steps control steps of n_sub RK4 plant steps of dt (s); every log_every-th instant logged
Timing = namedtuple("Timing", "n_steps dt n_sub log_every max_abs_state")
#: true and nominal packed parameters, state x = [eta, nu], angle flags, environment, the nominal model's
#: matrices and vectors (constant rows filled; see marinesmc.vehicles.base)
Plant = namedtuple("Plant", "p p_nom x ang env MX VC")
#: reference terms and table (see marinesmc.stages.reference), heading mode, x/y/psi indices, potential field,
#: path-following guidance parameters and state (empty: none; see marinesmc.stages.guidance)
Reference = namedtuple("Reference", "terms tab_t tab_c tab_mask heading ix iy ipsi apf apf_obstacles apf_state "
                       "guidance guidance_state")
#: disturbance frame, terms and table (see marinesmc.stages.disturbance), and the cosine terms' phase state
#: (n_terms x 2: cos, sin), which persists between calls
Disturbance = namedtuple("Disturbance", "frame terms tab_t tab_y trig")
#: delay lines, seeded noise and dropouts; previous pose for a differenced velocity (empty: measured)
Sensors = namedtuple("Sensors", "buf_eta buf_nu noise_eta noise_nu drop vel_st")
#: limits, actuation delay line, first-order lag, rate limit, thruster chain and its lag states
Actuators = namedtuple("Actuators", "u_lo u_hi buf_u lag_a u_lag du_max u_rl thrusters thr_x")
#: the controller's and the observer's parameters and state; number of controller internals; what they read of
#: the nominal model (a vehicles.base NEED_* mask); the controller's model of the thruster chain and its state
#: (empty: none; see marinesmc.stages.thrusters.deliverable)
Blocks = namedtuple("Blocks", "cp cs op os n_int need chain chain_x")
#: fault rows, their state and random draws (see marinesmc.stages.faults); whether thrusts are logged
Faults = namedtuple("Faults", "fp fs rnd log_thrust")
#: log array and what it holds; status and failure state (see the module docstring)
Log = namedtuple("Log", "log log_meas log_dhat status fail")

OK = 0
FAIL_NONFINITE = 1
FAIL_DIVERGED = 2
FAIL_SINGULAR = 3
FAIL_CONTROL = 4

FAIL_REASONS = {
    FAIL_NONFINITE: "state became non-finite (NaN or inf)",
    FAIL_DIVERGED: "state diverged (|x| above timing.max_abs_state)",
    FAIL_SINGULAR: "attitude reached the Euler-angle singularity (theta = +-pi/2)",
    FAIL_CONTROL: "control input became non-finite",
}


def log_layout(n: int, n_u: int, n_int: int, log_meas: bool = True, log_dhat: bool = True, n_thr: int = 0,
               n_thrust: int = 0, n_guid: int = 0) -> dict[str, tuple[int, int]]:
    """Column ranges of the log array: name -> (start, stop). Without delay or noise the
    measurement equals the state and is not logged; without an observer neither is the estimate.
    ``n_thrust``: with thruster faults, the commanded and delivered thrust per thruster (N); ``n_guid``:
    with guidance, its logged signals (marinesmc.stages.guidance.LOG_NAMES)."""
    names = [("t", 1), ("eta", n), ("nu", n), ("eta_ref", n)]
    if log_meas:
        names += [("eta_meas", n), ("nu_meas", n)]
    names += [("tau_cmd", n_u), ("tau_applied", n_u), ("tau_deliverable", n_u), ("disturbance", n)]
    if log_dhat:
        names += [("disturbance_estimate", n)]
    names += [("internals", n_int), ("thrusters", n_thr), ("thrust_cmd", n_thrust), ("thrust", n_thrust),
              ("guidance", n_guid)]
    out = {}
    c = 0
    for name, w in names:
        out[name] = (c, c + w)
        c += w
    return out


@njit(cache=True, inline="always", _nrt=False)
def _dist_stages(t, dt, n_sub, d_terms, d_tab_t, d_tab_y, tmp, dstage, trig, rot, exact):
    """Disturbance (in its own frame) at the RK4 stage times t + j dt/2, j = 0 .. 2 n_sub.

    The stage times of all control steps lie on one grid of spacing h = dt/2, so each cosine term
    is advanced by a rotation (cos, sin of omega h in ``rot``) instead of a new cos(); ``trig`` holds
    (cos, sin) of its phase and is recomputed exactly where ``exact`` (at every 256th control step, counted
    from the start of the run: the rounding drift stays below 1e-12). On return ``trig`` is at t + n_sub dt,
    the next control step's first stage; it persists between calls of the loop (the disturbance group), so
    a run split into chunks takes the very same phases as one run."""
    n = tmp.shape[0]
    m = d_terms.shape[0]
    h = 0.5 * dt
    if exact:
        for q in range(m):
            if int(d_terms[q, 1]) == COS:
                ph = d_terms[q, 3] * t + d_terms[q, 4]
                trig[q, 0] = math.cos(ph)
                trig[q, 1] = math.sin(ph)
    n_rows = 2 * n_sub + 1
    for j in range(n_rows):  # the tables (if any) first, then the terms added in order
        if d_tab_t.shape[0] > 1:
            dist_eval(t + j * h, d_terms[:0], d_tab_t, d_tab_y, tmp)
            for i in range(n):
                dstage[j, i] = tmp[i]
        else:
            for i in range(n):
                dstage[j, i] = 0.0
    for q in range(m):  # one term across the rows: its constants and phase stay in registers
        i = int(d_terms[q, 0])
        cos_term = int(d_terms[q, 1]) == COS
        amp, t_on, t_off = d_terms[q, 2], d_terms[q, 5], d_terms[q, 6]
        c, s_ = (trig[q, 0], trig[q, 1]) if cos_term else (1.0, 0.0)
        r0, r1 = rot[q, 0], rot[q, 1]
        for j in range(n_rows):
            if t_on <= t + j * h < t_off:
                dstage[j, i] += amp * c
            if cos_term and j < n_rows - 1:
                c, s_ = c * r0 - s_ * r1, s_ * r0 + c * r1
        if cos_term:
            trig[q, 0] = c
            trig[q, 1] = s_


#: the loop's scratch arrays (zeros at every call; see :func:`scratch`): J (n x n), W (5 x n), S (N_S x 2n), the
#: disturbance's RK4 stages, the rotations of its cosines, the n-vectors, input vectors, per-thruster vectors,
#: the controller's internals and the thruster chains' scratch ((m + 9) x m: allocation, then the controller's
#: chain's thrust, u_raw, pwm)
Scratch = namedtuple("Scratch", "J W S dstage rot sv su st internals wt")

#: rows of the scratch arrays: n-vectors, input vectors, per-thruster vectors
_SV, _SU, _ST = 9, 7, 4


def scratch(n: int, n_sub: int, n_dist_terms: int, n_u: int, n_thr: int, n_int: int) -> Scratch:
    """The scratch arrays :func:`run_loop` works in, for n DOFs, n_sub plant steps per control step, a
    disturbance of ``n_dist_terms`` terms, n_u inputs, n_thr thrusters and n_int controller internals. The
    loop allocates nothing: its caller allocates these once and zeros them before every call
    (each array's ``fill(0.0)``), so a run split into chunks equals one run."""
    return Scratch(np.zeros((n, n)), np.zeros((5, n)), np.zeros((N_S, 2 * n)), np.zeros((2 * n_sub + 1, n)),
                   np.zeros((n_dist_terms, 2)), np.zeros((_SV, n)), np.zeros((_SU, n_u)),
                   np.zeros((_ST, max(n_thr, 1))), np.zeros(max(n_int, 1)), np.zeros((n_thr + 9, max(n_thr, 1))))


@njit(cache=True, _nrt=False)
def run_loop(k_start, k_stop, control, rk4_step, vmodel, vkin, vtruth, guide, sensor_faults, command_faults,
             actuator_faults, thrusters_apply, thruster_lag_output, apf_apply, timing, plant, ref, dist, sens, act,
             blocks, faults, lg, scr):
    """Run control steps k_start .. k_stop-1 (k = n_steps logs the final state only). ``control`` is
    the control update of the scenario's controller and observer (a compiled function of signature
    :data:`CONTROL_SIG`); ``rk4_step``, ``vmodel``, ``vkin``, ``vtruth`` are the vehicle structure's
    kernels (see :mod:`marinesmc.vehicles.base`); ``guide`` the path-following guidance (called where
    the reference group's guidance parameters are not empty); ``sensor_faults`` .. ``apf_apply`` the optional
    stages (:func:`stages`: each called only where the scenario has it); the other arguments are the named
    groups above, ``scr`` the :data:`Scratch` arrays, zeros (see :func:`scratch`).

    Compiled without reference counting (numba's ``_nrt=False``): it allocates nothing, so each view it
    takes costs no atomic increment and decrement (lock-prefixed instructions, a full memory barrier on
    most CPUs)."""
    J, W, S, dstage, rot, sv, su, st, internals, wt = scr
    n_steps, dt, n_sub, log_every, max_abs_state = timing
    p_plant, p_nom, x, ang, ep, MX, VC = plant
    ref_terms, ref_tab_t, ref_tab_c, ref_tab_mask, heading, ix, iy, ipsi, ap, apf_obs, apf_st, gp, gst = ref
    d_frame, d_terms, d_tab_t, d_tab_y, trig = dist
    buf_eta, buf_nu, noise_eta, noise_nu, drop, vel_st = sens
    u_lo, u_hi, buf_u, lag_a, u_lag, du_max, u_rl, tp, thr_x = act
    cp, cs, op, os, n_int, need, tc, tcx = blocks
    fp, fs, f_rnd, log_thrust = faults
    log, log_meas, log_dhat, status, fail = lg
    n = x.shape[0] // 2
    nx = 2 * n
    n_u = u_lo.shape[0]
    Tc = dt * n_sub
    tmp, d, r, rd, rdd, eta_m, nu_m, eta_g, dhat = sv[0], sv[1], sv[2], sv[3], sv[4], sv[5], sv[6], sv[7], sv[8]
    # eta_g: with guidance, the controller's pose (x, y replaced by the body distances)
    w6, u_cmd, u_sat, u_app, u_tgt, u_lim, u_dlv = su[0], su[1], su[2], su[3], su[4], su[5], su[6]
    u_raw, f_thr, pwm, f_thr0 = st[0], st[1], st[2], st[3]  # f_thr0: the chain's thrust before a fault
    n_dt = d_terms.shape[0]
    for q in range(n_dt):
        rot[q, 0] = math.cos(0.5 * dt * d_terms[q, 3])
        rot[q, 1] = math.sin(0.5 * dt * d_terms[q, 3])
    has_dist = d_terms.shape[0] > 0 or d_tab_t.shape[0] > 1
    n_thr = int(tp[0]) if tp.shape[0] > 0 else 0
    thr_lag = n_thr > 0 and tp[TP_LAG] != 0.0
    has_rate = False
    for i in range(n_u):
        if du_max[i] < 1e300:
            has_rate = True
    has_guid = gp.shape[0] > 0
    n_gl = len(LOG_STATE) if has_guid else 0
    D_eta = buf_eta.shape[0]
    D_nu = buf_nu.shape[0]
    D_u = buf_u.shape[0]
    has_noise_eta = noise_eta.shape[0] > 0
    has_noise_nu = noise_nu.shape[0] > 0
    has_drop = drop.shape[0] > 0
    f_sens, f_jit, f_cmd, f_act = fault_flags(fp)
    n_tl = n_thr if log_thrust else 0

    for k in range(k_start, k_stop):
        t = k * Tc
        status[1] = k  # the step under way (a kernel that raises leaves it here)
        # ---- measurement with delay lines (ring buffers prefilled with the first sample)
        for i in range(n):
            eta_m[i] = x[i]
            nu_m[i] = x[n + i]
            if has_noise_eta:
                eta_m[i] += noise_eta[k, i]
            if has_noise_nu:
                nu_m[i] += noise_nu[k, i]
        if f_sens:
            sensor_faults(k, t, fp, fs, f_rnd, eta_m, nu_m)
        if k == 0:
            for j in range(D_eta):
                for i in range(n):
                    buf_eta[j, i] = eta_m[i]
            for j in range(D_nu):
                for i in range(n):
                    buf_nu[j, i] = nu_m[i]
        we, rd_e, wn, rd_n = 0, 0, 0, 0  # ring positions (a line of length 1: always 0, no division)
        if D_eta > 1:
            we, rd_e = k % D_eta, (k + 1) % D_eta
        if D_nu > 1:
            wn, rd_n = k % D_nu, (k + 1) % D_nu
        if f_jit:  # the delay lines are longer than the nominal delays: read at nominal + extra
            rd_e, rd_n = jitter_read(k, fp, f_rnd, D_eta, D_nu)
        if has_drop:  # a lost sample repeats the previous one (sample and hold; never lost at k = 0)
            if drop[k, 0] != 0:
                for i in range(n):
                    eta_m[i] = buf_eta[(k - 1) % D_eta, i]
            if drop[k, 1] != 0:
                for i in range(n):
                    nu_m[i] = buf_nu[(k - 1) % D_nu, i]
        for i in range(n):
            buf_eta[we, i] = eta_m[i]
            buf_nu[wn, i] = nu_m[i]
        for i in range(n):
            eta_m[i] = buf_eta[rd_e, i]
            nu_m[i] = buf_nu[rd_n, i]
        # ---- reference, observer, controller
        ref_eval(t, ref_terms, ref_tab_t, ref_tab_c, ref_tab_mask, heading, ix, iy, ipsi, r, rd, rdd)
        if ap.shape[0] > 0:  # potential-field avoidance shifts the reference (see marinesmc.stages.avoidance)
            apf_apply(t, Tc, ap, apf_obs, apf_st, heading, ix, iy, ipsi, r, rd, rdd)
        if vel_st.shape[0] > 0:  # velocity from differencing the (delayed, noisy) pose: nu = J^-1 d(eta)/dt
            if k == 0:  # no earlier pose: start from the measured velocity
                for i in range(n):
                    vel_st[i] = eta_m[i]
            else:
                vkin(eta_m, MX)  # J, J^-1 at eta_m (the nominal model is evaluated again below)
                for i in range(n):
                    de = eta_m[i] - vel_st[i]
                    if ang[i] != 0:
                        de = (de + math.pi) % (2.0 * math.pi) - math.pi
                    tmp[i] = de / Tc
                    vel_st[i] = eta_m[i]
                jinv_mul(MX, tmp, nu_m)
        # the nominal model at the measurement; observer estimate, controller, saturation, observer update
        vmodel(p_nom, eta_m, nu_m, need, MX, VC)
        eta_ctl = eta_m
        if has_guid:  # LOS references; the controller sees its path coordinates
            guide(Tc, gp, gst, eta_m, nu_m, eta_g, r, rd, rdd, MX, VC)
            eta_ctl = eta_g
        if not control(t, Tc, ang, eta_ctl, nu_m, r, rd, rdd, cp, cs, op, os, u_lo, u_hi, u_cmd, u_sat, dhat,
                       internals, MX, VC, W, J, tc, tcx, u_lim, u_dlv, wt):  # J: free scratch here
            status[0] = 4
            status[1] = k
            fail[0] = t
            for i in range(nx):  # element by element: a slice assignment compiles a shape-checked raise (4 s)
                fail[1 + i] = x[i]
            return
        if has_guid:  # logged: the nearest path point as the x, y reference
            guidance_log_ref(gp, gst, r)
        if k == 0:
            for j in range(D_u):
                for i in range(n_u):
                    buf_u[j, i] = 0.0
        wu, ru = 0, 0
        if D_u > 1:
            wu, ru = k % D_u, (k + 1) % D_u
        for i in range(n_u):
            buf_u[wu, i] = u_sat[i]
        if f_cmd:  # a lost command does not reach the plant side
            command_faults(k, fp, fs, buf_u, wu)
        for i in range(n_u):
            u_app[i] = buf_u[ru, i]
        if n_thr > 0:  # thruster chain: allocation, saturation, PWM, dead zones, thrust; T thrust
            thrusters_apply(tp, u_app, w6, u_raw, f_thr, pwm, thr_x, wt)
            if f_act:  # thruster faults on the static thrusts; the wrench again from them
                for j in range(n_thr):
                    f_thr0[j] = f_thr[j]
                actuator_faults(k, fp, fs, f_thr)
                thrust_wrench(tp, f_thr, w6)
            if thr_lag:  # what the lagged thrusters deliver now (the states move per plant step)
                thruster_lag_output(tp, f_thr, thr_x, w6, False)
            for i in range(n_u):
                u_app[i] = w6[i]
        elif f_act:  # thruster-equivalent faults on the input channels
            actuator_faults(k, fp, fs, u_app)
        for i in range(n_u):
            if lag_a > 0.0 or has_rate:  # lag and/or rate limit: the plant sees the actuator state
                u_tgt[i] = u_app[i]
                if has_rate and du_max[i] < 1e300:
                    u_app[i] = u_rl[i]
                elif lag_a > 0.0:
                    u_app[i] = u_lag[i]
        if has_dist:
            _dist_stages(t, dt, n_sub, d_terms, d_tab_t, d_tab_y, tmp, dstage, trig, rot, k % 256 == 0)
        # ---- log
        if k % log_every == 0:
            row = k // log_every
            # d: the disturbance of stage 0 in the frame of nu, plus the wrench of moving water
            vtruth(p_plant, ep, t, x, dstage[0], d_frame == FRAME_EARTH, d, S, J)
            c = 0
            log[row, c] = t
            c += 1
            for i in range(nx):
                log[row, c + i] = x[i]
            c += nx
            for i in range(n):
                log[row, c + i] = r[i]
            c += n
            if log_meas:
                for i in range(n):
                    log[row, c + i] = eta_m[i]
                    log[row, c + n + i] = nu_m[i]
                c += 2 * n
            for i in range(n_u):
                log[row, c + i] = u_cmd[i]
                log[row, c + n_u + i] = u_app[i]
                log[row, c + 2 * n_u + i] = u_dlv[i]
            c += 3 * n_u
            for i in range(n):
                log[row, c + i] = d[i]
            c += n
            if log_dhat:
                for i in range(n):
                    log[row, c + i] = dhat[i]
                c += n
            for i in range(n_int):
                log[row, c + i] = internals[i]
            c += n_int
            for i in range(n_thr):
                log[row, c + i] = u_raw[i]
            c += n_thr
            for i in range(n_tl):
                log[row, c + i] = f_thr0[i]
                log[row, c + n_tl + i] = f_thr[i]
            c += 2 * n_tl
            for i in range(n_gl):
                log[row, c + i] = gst[LOG_STATE[i]]
            status[2] = row + 1
        if k >= n_steps:
            break
        # ---- plant: n_sub RK4 steps with the input held
        for sub in range(n_sub):
            ts = t + sub * dt
            if lag_a > 0.0 or has_rate:
                for i in range(n_u):
                    v = u_tgt[i]
                    if lag_a > 0.0:
                        u_lag[i] = v + (u_lag[i] - v) * lag_a
                        v = u_lag[i]
                    if du_max[i] < 1e300:  # move at most du_max = rate * dt per plant step
                        dv = v - u_rl[i]
                        if dv > du_max[i]:
                            dv = du_max[i]
                        elif dv < -du_max[i]:
                            dv = -du_max[i]
                        u_rl[i] += dv
                        v = u_rl[i]
                    u_app[i] = v
            if thr_lag:
                thruster_lag_output(tp, f_thr, thr_x, u_app, True)
            # one RK4 step of the vehicle structure (the disturbance of stages 2 sub .. 2 sub + 2)
            code = rk4_step(p_plant, ep, ts, dt, x, u_app, dstage, 2 * sub, d_frame == FRAME_EARTH, max_abs_state,
                            S, J)
            if code != 0:
                status[0] = code
                status[1] = k
                fail[0] = ts
                for i in range(nx):
                    fail[1 + i] = x[i]
                return
            for i in range(nx):
                x[i] = S[S_XT, i]
