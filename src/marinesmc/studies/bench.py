"""Benchmarks printed by ``marinesmc bench`` (never asserted by tests).

Figures:

* compile cost of the closed loop on first use (fresh, empty numba cache, in a subprocess) and
  with the numba cache warm (second subprocess on the same cache), both including the import;
* the 100 s run of the 6-DOF ROV under PID at a 1 ms plant step, fully logged
  (``rov6-pid-station``): wall time of the compiled loop and of the whole ``simulate`` call;
* per plant step: the Zhou & Mu case-2 FSMC-FDO loop (fully logged, and logging every 100th
  sample), and the C reference's own workload (its reference, no disturbance) in our loop,
  against marinesmc's C reference ``rov6_fsmc_fdo.c`` shipped with the package (``marinesmc/data/bench/``)
  compiled with the system compiler (``gcc -O2``, else ``cc -O2``), timed interleaved in the same invocation
  (best of ``repeats``; the ratio is the figure to read, not the absolute times);
* the C reference's agreement with the external program it is checked against (``rov6_ref.c``, where one is
  at hand: see :func:`find_external_reference`): both run the same steps, and their final states must agree
  to :data:`C_AGREEMENT_TOL`;
* ``Controller.step`` from Python, in units of the C reference's step;
* study throughput: the 40 runs of ``tugal2022-circle-mc`` (BlueROV2, waves, 8 thrusters, noise) on every core
  through one process pool, its start-up (the workers started, the kernels compiled or loaded into each) timed
  apart from the runs; the runs in vehicle-steps per second and as a fraction of the physical limit (one C
  loop per core);
* the allocation guard: no per-step kernel's LLVM IR calls ``NRT_MemInfo_alloc`` (or counts references), and
  the loop allocates no array, for 5 steps or for 100 (numba's allocation statistics);
* the cost of editing a plugin controller and rerunning its scenario: ``marinesmc run`` in a fresh process on a
  cache that holds the library's kernels, after the plugin's gain was changed;
* ``marinesmc reproduce`` whole (every default study and scenario, one worker per usable core) from an empty
  numba cache and again with it warm (``--no-reproduce`` leaves it out);
* the batched Gymnasium environment: environment steps per second of 64 copies of ``bluerov2-pid-circle`` (33
  plant steps each) with random actions, in one process and split over every core (one
  ``TrackingVectorEnv`` per process; fresh interpreters, skipped without gymnasium).

Every block of figures names the CPU it was measured on (model and vector flags,
:func:`marinesmc._machine.cpu_description`), and every figure is printed against its target (:data:`TARGETS`).
``marinesmc bench --check`` exits 1 where a checked figure misses its strict target; ``--lenient`` checks the
lenient ones instead (what CI runs: shared machines vary by 2x). A figure that could not be measured (no C
compiler) fails a strict check and is skipped by a lenient one; an ``optional`` one (the agreement with the
external program, which users do not have; the Gymnasium figure without the extra; ``reproduce`` with
``--no-reproduce``) is skipped by both.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from numba import njit
from rich.console import Console

from marinesmc._machine import cpu_description, cpu_model, cpu_vector_flags
from marinesmc._version import __version__
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import load_scenario, load_study
from marinesmc.sim.runner import simulate
from marinesmc.sim.runtime import Controller
from marinesmc.stages.thrusters import thrusters_apply


@dataclass(frozen=True)
class Target:
    """A figure's target: ``value <= strict`` (``upper``) or ``value >= strict``; ``lenient`` likewise; checked by
    ``--check`` only where ``checked``. ``figure``: its key in :func:`run_bench`'s figures; ``passfail``: a
    figure that is 1 (pass) or 0 (fail); ``optional``: a figure that needs what users do not have (the external
    C program, gymnasium) or that was not asked for (``--no-reproduce``), skipped by both checks where it was not
    measured."""

    figure: str
    strict: float
    lenient: float
    upper: bool = True
    checked: bool = True
    unit: str = ""
    passfail: bool = False
    optional: bool = False

    def met(self, value: float, lenient: bool = False) -> bool:
        """Whether ``value`` meets the strict (or, where ``lenient``, the lenient) limit: at most it for an
        ``upper`` target, at least it otherwise."""
        lim = self.lenient if lenient else self.strict
        return value <= lim if self.upper else value >= lim


#: the speed targets (strict) and what CI accepts on a shared machine (lenient, about 2x what a 2-core AMD
#: EPYC measures); every ratio to C divides by marinesmc's C reference (:data:`C_REFERENCE`)
TARGETS: dict[str, Target] = {
    "loop / C (zhou2024-case2 FSMC-FDO, every 100th sample logged)":
        Target("ratio_case2_fsmc_fdo_vs_c", 1.25, 5.0, unit="x C"),
    "Controller.step / C step (tugal2022-circle SMC-TDE, 8 thrusters, PWM)":
        Target("controller_step_over_c", 40.0, 150.0, unit="C steps"),
    "Monte Carlo throughput, steady (tugal2022-circle-mc, one pool) / one C loop per core":
        Target("throughput_over_c_limit", 0.85, 0.15, upper=False),
    "constrained thrust allocation, 8 thrusters, per control step":
        Target("allocation_us_constrained", 5.0, 15.0, unit="us"),
    "allocation guard (per-step kernels and the loop allocate nothing per step)":
        Target("allocation_guard", 1.0, 1.0, upper=False, passfail=True),
    "C reference agrees with the external program (final state, max abs difference <= 1e-12)":
        Target("c_reference_agreement", 1.0, 1.0, upper=False, passfail=True, optional=True),
    "first use of one scenario, empty numba cache (import + compile + 10 ms run)":
        Target("compile_cold_s", 5.0, 60.0, unit="s"),
    "tan2025-s2 full fractional memory / 10 s window":
        Target("tan2025_full_over_10s_window", 3.0, 6.0),
    "Python controller, the loop around the user's code per control period (50 Hz, 20 plant steps)":
        Target("python_controller_loop_us", 100.0, 400.0, unit="us"),
    "editing a plugin controller, then rerunning its scenario (fresh process; the library's kernels cached)":
        Target("plugin_edit_rerun_s", 3.0, 30.0, unit="s"),
    "marinesmc reproduce, empty numba cache (every default study and scenario, one worker per core)":
        Target("reproduce_cold_s", 40.0, 400.0, unit="s", optional=True),
    "marinesmc reproduce, numba cache warm":
        Target("reproduce_warm_s", 15.0, 150.0, unit="s", optional=True),
    "Gymnasium batched environment, bluerov2-pid-circle, 64 copies on every core (env-steps/s)":
        Target("gym_env_steps_per_s", 31000.0, 8000.0, upper=False, unit="steps/s", optional=True),
}

_GYM_SNIPPET = r"""
import sys
try:
    import gymnasium  # noqa: F401
except ImportError:
    print("NO_GYMNASIUM")
    raise SystemExit(0)
from marinesmc.bridges.gym import env_steps_per_second
if __name__ == "__main__":
    rate, batched = env_steps_per_second("bluerov2-pid-circle", int(sys.argv[1]), int(sys.argv[2]), seconds=3.0)
    print("RATE", rate, int(batched))
"""


def gym_env_steps(num_envs: int, processes: int) -> tuple[float, bool] | None:
    """Environment steps per second of ``num_envs`` copies of ``bluerov2-pid-circle`` split over ``processes``
    processes (:func:`marinesmc.bridges.gym.env_steps_per_second`, run in a fresh interpreter) and whether they ran
    batched; None without gymnasium."""
    with tempfile.TemporaryDirectory(prefix="marinesmc-bench-gym-") as d:
        script = Path(d) / "gym_rate.py"
        script.write_text(_GYM_SNIPPET, encoding="utf-8")
        out = subprocess.run([sys.executable, str(script), str(num_envs), str(processes)], capture_output=True,
                             text=True, check=True).stdout
    if "NO_GYMNASIUM" in out:
        return None
    m = re.search(r"RATE ([0-9.eE+-]+) ([01])", out)
    if m is None:
        raise RuntimeError(f"unexpected output of the Gymnasium benchmark: {out!r}")
    return float(m.group(1)), m.group(2) == "1"


_COMPILE_SNIPPET = r"""
import time
t0 = time.perf_counter()
import marinesmc
r = marinesmc.simulate("rov6-pid-station", {"timing.duration": 0.01})
print("SECONDS", time.perf_counter() - t0)
"""


#: a user's plugin controller (a PD on the earth-frame error) whose gain ``GAIN`` the bench edits between runs
_PLUGIN_SOURCE = '''"""The bench's plugin controller: tau = J^T GAIN (kp e + kd e_dot) on the earth-frame error e."""

from typing import Literal

import numpy as np
from numba import njit

from marinesmc.blocks import BlockContext, ControllerSpec, Packed, PerDof, per_dof, register_controller
from marinesmc.controllers.common import tracking
from marinesmc.vehicles.base import MX_J, input_map_inv

GAIN = {gain!r}


class BenchPDSpec(ControllerSpec):
    """PD: kp (N/m, N m/rad) and kd (N s/m, N m s/rad) per DOF."""

    kind: Literal["bench_pd"]
    kp: PerDof
    kd: PerDof = {{}}


def pack(spec: BenchPDSpec, ctx: BlockContext) -> Packed:
    """Spec + vehicle -> parameters [kp(n), kd(n)], no state, no internals."""
    kp = per_dof(spec.kp, ctx.dof, "controller.kp")
    kd = per_dof(spec.kd, ctx.dof, "controller.kd")
    return Packed(params=np.concatenate([kp, kd]), state=np.zeros(0), internals=[])


@njit(cache=True)
def step(cp, cs, t, Tc, ang, eta, nu, r, rd, rdd, dhat, u_lo, u_hi, MX, VC, u, internals, w1, w2, w3, W):
    n = eta.shape[0]
    J = MX[MX_J]
    for i in range(n):
        e, ed = tracking(i, eta, nu, r, rd, ang, J)
        w1[i] = -GAIN * (cp[i] * e + cp[n + i] * ed)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += J[j, i] * w1[j]
        w2[i] = acc
    input_map_inv(MX, w2, u)


register_controller("bench_pd", BenchPDSpec, pack, step)
'''

_PLUGIN_SCENARIO = """name = "bench-plugin-rov6"
plugins = ["bench_pd.py"]
[vehicle]
model = "zhou2024_rov"
[timing]
duration = 1.0
plant_rate_hz = 1000.0
control_rate_hz = 100.0
[reference]
kind = "step"
value = { x = 1.0, z = 1.0 }
[controller]
kind = "bench_pd"
kp = { x = 400.0, y = 400.0, z = 400.0, phi = 200.0, theta = 200.0, psi = 200.0 }
kd = { x = 600.0, y = 600.0, z = 600.0, phi = 150.0, theta = 150.0, psi = 150.0 }
"""


def plugin_edit_seconds(env: dict[str, str], work: Path, edits: int = 2) -> float:
    """The wall time (s) of ``marinesmc run`` on a scenario of a plugin controller just edited (its gain
    changed), in a fresh process on the numba cache of ``env`` (warmed first by a run of the unedited plugin): the
    interpreter's start, the import, the compile of what the edit invalidates (the plugin's kernel and the control
    update around it) and a 1 s run of the 6-DOF ROV. The best of ``edits`` edits."""
    d = work / "plugin"
    d.mkdir(parents=True, exist_ok=True)
    (d / "bench-plugin.toml").write_text(_PLUGIN_SCENARIO, encoding="utf-8")
    best = float("inf")
    for k in range(edits + 1):
        (d / "bench_pd.py").write_text(_PLUGIN_SOURCE.format(gain=1.0 + 0.1 * k), encoding="utf-8")
        wall = _command_seconds(["run", str(d / "bench-plugin.toml"), "--out", str(d / f"out{k}")], env,
                                "the plugin run")
        if k > 0:  # run 0 fills the cache with what the edits leave valid
            best = min(best, wall)
    return best


def reproduce_seconds(env: dict[str, str], out: Path, ids: list[str] | None = None) -> float:
    """The wall time (s) of ``marinesmc reproduce [ids] --out out`` in a fresh process with ``env`` (its
    ``NUMBA_CACHE_DIR``: empty for a cold figure, filled by an earlier call for a warm one)."""
    return _command_seconds(["reproduce", *(ids or []), "--out", str(out)], env, "marinesmc reproduce")


def _command_seconds(args: list[str], env: dict[str, str], what: str) -> float:
    """The wall time (s) of ``python -m marinesmc ARGS`` in a fresh process with ``env``; RuntimeError naming
    ``what`` and the end of its output where it fails."""
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "marinesmc", *args], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        raise RuntimeError(f"{what} failed: {(run.stderr or run.stdout).strip()[-500:]}")
    return wall


def _subprocess_seconds(env: dict[str, str]) -> float:
    out = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env, capture_output=True, text=True,
                         check=True)
    m = re.search(r"SECONDS ([0-9.eE+-]+)", out.stdout)
    if not m:  # pragma: no cover - the snippet always prints
        raise RuntimeError(out.stdout + out.stderr)
    return float(m.group(1))


_GUARD_SNIPPET = r"""
import json, re
import marinesmc
from marinesmc.sim import precompile, warm
from marinesmc.sim.loop import run_loop
from marinesmc.scenario.ids import load_scenario
from marinesmc.sim.build import build
from marinesmc.sim.runner import Runner

# compile everything in this process: its IR stays inspectable
precompile.start_beside_loop = lambda built, stages: None
from numba.core.runtime import _nrt_python, rtsys

_nrt_python.memsys_enable_stats()
out = {"kernels": {}, "loop_allocs": []}
faults = [{"kind": "thruster_loss", "thruster": "T1", "start": 0.02}, {"kind": "command_loss", "start": 0.1},
          {"kind": "sensor_bias", "channels": "eta.x", "bias": 0.1, "start": 0.0},
          {"kind": "delay_jitter", "signals": ["eta"], "max_delay": 0.002, "start": 0.0}]
scenarios = [dict(warm.WARM_SCENARIO, faults=faults, sensors={"delay": {"eta": 2}},
                  actuators={"thrusters": {"lag": "t200"}, "allocation": "constrained", "thrust_rate_limit": 500.0}),
             marinesmc.load_study("zhou2024-case2")[0].to_dict(), "otter-ilos-pid"]
entries = {}
for spec in scenarios:
    sc = load_scenario(spec, {"timing.duration": 10.0})  # at least 105 control steps at every rate here
    runner = Runner(build(sc))
    _, kernels, _ = runner.compiled()
    for fn in (run_loop, *kernels):  # the loop and what it calls through pointers: every per-step kernel
        entries[f"{fn.py_func.__module__}.{fn.__name__}"] = fn  # is linked into one of their modules
    counts = []
    for k0, k1 in ((0, 5), (5, 105)):  # 5 steps, then 100: none in either (the caller allocates the scratch)
        before = rtsys.get_allocation_stats().alloc
        runner.step(k0, k1)
        counts.append(rtsys.get_allocation_stats().alloc - before)
    out["loop_allocs"].append([sc.name, counts])
for key, fn in entries.items():
    n = rc = 0
    for sig, ir in fn.inspect_llvm().items():
        n += len(re.findall(r"call [^\n]*@NRT_MemInfo_alloc", ir))
        # the kernels' own functions, not numba's Python and C-callable wrappers around them
        body = "\n".join(f for f in re.split(r"\n(?=define )", ir) if f.startswith("define")
                         and not re.search(r"@(?:_ZN7cpython|cfunc\.|NRT_)", f.split("\n", 1)[0]))
        rc += len(re.findall(r"call [^\n]*@NRT_(?:incref|decref)\(", body))
    out["kernels"][key] = (n, rc)
print("GUARD", json.dumps(out), flush=True)
import os
os._exit(0)  # numba's teardown after reading IR can abort; everything is printed
"""

def allocation_guard(env: dict[str, str]) -> tuple[bool, list[str], dict]:
    """Compile the loop and three scenarios' kernels in a fresh process (empty cache, so that their LLVM IR
    can be read: the loop and the kernels it calls through pointers, each module with the kernels it calls
    linked in) and check that (a) none calls ``NRT_MemInfo_alloc``, (b) none calls ``NRT_incref`` /
    ``NRT_decref`` (atomic reference counts: the kernels are compiled with ``_nrt=False``) and (c) the loop
    allocates no array, for 5 steps or for 100 (its caller hands it the scratch arrays). Returns (passed, the
    offenders, details)."""
    import json

    proc = subprocess.run([sys.executable, "-c", _GUARD_SNIPPET], env=env, capture_output=True, text=True)
    m = re.search(r"^GUARD (.*)$", proc.stdout, re.M)
    if proc.returncode != 0 or not m:  # e.g. a kernel compiled with _nrt=False that allocates: numba refuses it
        lines = (proc.stderr or proc.stdout).strip().splitlines()
        what = [ln.strip() for ln in lines if "No implementation of function" in ln]
        # numba's typing trace, innermost call first: the kernel that allocates ("typing of call at FILE (LINE)")
        where = [ln.strip() for ln in lines if "typing of call at" in ln and "marinesmc" in ln
                 and "site-packages" not in ln]
        msg = " | ".join(dict.fromkeys(what[:1] + where[:1] + lines[-1:]))
        return False, [f"the guard's process failed: {msg}"], {}
    got = json.loads(m.group(1))
    bad = [f"{k}: {n} call(s) of NRT_MemInfo_alloc" for k, (n, _) in got["kernels"].items() if n]
    bad += [f"{k}: {rc} reference-count call(s) (NRT_incref/NRT_decref): compile it with _nrt=False"
            for k, (_, rc) in got["kernels"].items() if rc]
    bad += [f"run_loop allocates in {name}: {a} arrays for 5 steps, {b} for 100 (it should allocate none)"
            for name, (a, b) in got["loop_allocs"] if a or b]
    return not bad, bad, got


@dataclass(frozen=True)
class Throughput:
    """A study's runs through one process pool: ``runs`` runs of ``vehicle_steps`` plant steps in all on
    ``jobs`` workers; ``startup_s``: the pool started and the kernels compiled (or loaded from the numba cache)
    into every worker; ``runs_s``: the runs themselves, once the workers are warm (s; the best of ``passes``)."""

    runs: int
    vehicle_steps: int
    jobs: int
    startup_s: float
    runs_s: float
    passes: int = 1

    @property
    def rate(self) -> float:
        """The steady throughput: vehicle-steps per second of the runs on warm workers."""
        return self.vehicle_steps / self.runs_s

    @property
    def rate_with_startup(self) -> float:
        """Vehicle-steps per second counting the start-up too (what one study started from nothing gives)."""
        return self.vehicle_steps / (self.startup_s + self.runs_s)


def load_kernels(datas: list[dict], hold_s: float = 0.0) -> int:
    """Compile or load every kernel the scenarios (plain data) need into this process (a pool worker), taking
    at least ``hold_s`` seconds in all (so that the tasks given at once to a pool spread over its workers);
    returns the process id, so that the caller can see which workers it reached."""
    from marinesmc.sim.warm import warm_up

    t0 = time.perf_counter()
    warm_up(1, [load_scenario(d) for d in datas])
    time.sleep(max(0.0, hold_s - (time.perf_counter() - t0)))
    return os.getpid()


def throughput(study: str = "tugal2022-circle-mc", jobs: int = 0, passes: int = 2) -> Throughput:
    """A study's runs as a user meets them (see :class:`Throughput`): one pool of ``jobs`` processes (0: one per
    usable core) started once, its start-up (the workers, the kernels compiled side by side, then loaded into
    every worker) timed apart from the runs, which then go through the same pool ``passes`` times (the best
    pass is kept: on warm workers a pass costs the same, but for the machine's noise). A vehicle-step is one
    plant step of one run."""
    from marinesmc.sim.build import build
    from marinesmc.studies.engine import open_pool, records_of

    scs = load_study(study)
    steps = 0
    for sc in scs:
        b = build(sc)
        steps += b.n_steps * b.n_sub
    datas = [sc.to_dict() for sc in scs]
    jobs = jobs or usable_cores()
    t0 = time.perf_counter()
    with open_pool(jobs, None, scs) as pool:
        if pool is None:  # one job: the runs go in this process
            load_kernels(datas)
        else:  # one task per worker, each held a moment so that no worker takes two
            reached: set[int] = set()
            for _ in range(3):
                reached.update(f.result() for f in [pool.submit(load_kernels, datas, 0.25)
                                                    for _ in range(pool.workers)])
                if len(reached) >= pool.workers:
                    break
        startup = time.perf_counter() - t0
        best = float("inf")
        for _ in range(passes):
            t1 = time.perf_counter()
            outs = records_of(datas, pool)
            best = min(best, time.perf_counter() - t1)
            failed = {sc.name: msg for sc, (_, _, msg) in zip(scs, outs, strict=True) if msg is not None}
            if failed:
                raise RuntimeError(f"{study}: runs failed: {failed}")
    return Throughput(len(scs), steps, jobs, startup, best, passes)


def python_loop_us(duration: float = 60.0) -> float:
    """The wall time (us) per control period of a Python controller's loop without the user's code: a
    ``kind = "python"`` PD on ``bluerov2-pid-station`` (the user's time measured and taken out), second of two
    runs (the first loads the compiled plant)."""
    import tempfile

    code = ("class PD:\n    def __init__(self):\n        pass\n    def reset(self, t0, scenario):\n        pass\n"
            "    def step(self, t, eta, nu, ref):\n        return 50.0 * (ref.eta - eta) - 40.0 * nu\n")
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "bench_pd.py"
        f.write_text(code)
        over = {"controller": {"kind": "python", "object": f"{f}:PD"}, "timing.duration": duration}
        from marinesmc.sim.entry import simulate as run_any

        run_any("bluerov2-pid-station", {**over, "timing.duration": 1.0})
        res = run_any("bluerov2-pid-station", over)
    return 1e6 * float(res.provenance["python_controller"]["loop_overhead_per_step_s"])


def benchmark_throughput(jobs: int = 0, draws: int = 8) -> tuple[float, int, float]:
    """(runs per second, runs, wall s) of one task's held-out evaluation in the benchmark (PID on
    ``rov-station-waves``, ``draws`` draws) through a pool of ``jobs`` processes, the cache of searches unused."""
    from marinesmc.studies import benchmark as bm
    from marinesmc.studies.engine import open_pool

    task = bm.load_task("rov-station-waves")
    e = bm.Entrant("pid", "pid")
    with open_pool(jobs or usable_cores(), None, None) as pool:
        bm.evaluate(task, e, {}, 2, pool, bm._Cache(None))  # compiled (or loaded) into the cache first
        t0 = time.perf_counter()
        bm.evaluate(task, e, {}, draws, pool, bm._Cache(None))
        wall = time.perf_counter() - t0
    return draws / wall, draws, wall


def usable_cores() -> int:
    """The cores this process may run on (its affinity, not the host's count), at most 8: the default job
    count of run_many, reproduce and tune (marinesmc._pool.default_jobs)."""
    from marinesmc._pool import default_jobs

    return default_jobs()


#: marinesmc's C reference, shipped with the package: the denominator of every ratio to C
C_REFERENCE = Path(__file__).resolve().parent.parent / "data" / "bench" / "rov6_fsmc_fdo.c"
#: plant steps of each timed C run and of the agreement check (200 s at 1 ms)
C_STEPS = 200_000
#: the largest absolute difference allowed between the final states (m, rad, m/s, rad/s) of the C reference and
#: the external program after :data:`C_STEPS` steps
C_AGREEMENT_TOL = 1e-12
#: the file name of the external program the C reference is checked against
EXTERNAL_NAME = "rov6_ref.c"


def external_beside_checkout() -> Path | None:
    """The external program of the project's development checkout, ``../shared/bench/rov6_ref.c`` relative to the
    repository this source tree is in (``<repository>/src/marinesmc/studies/bench.py``), where it exists; None
    elsewhere (an installed package has no repository around it)."""
    here = Path(__file__).resolve()
    if len(here.parents) < 5:
        return None
    repo = here.parents[3]
    found = repo.parent / "shared" / "bench" / EXTERNAL_NAME
    return found if (repo / "pyproject.toml").is_file() and found.is_file() else None


def find_external_reference(path: Path | None = None) -> Path | None:
    """The external C program to check the C reference against: ``path`` (``--c-ref``; None where it is not a
    file), else $MARINESMC_C_REF where it names a file, else :func:`external_beside_checkout`; None where none is
    at hand (the agreement is then not measured)."""
    if path is not None:
        return path if path.is_file() else None
    env = os.environ.get("MARINESMC_C_REF")
    if env and Path(env).is_file():
        return Path(env)
    return external_beside_checkout()


def c_compiler() -> str | None:
    """The system C compiler: ``gcc``, else ``cc``, on PATH; None where there is neither."""
    return shutil.which("gcc") or shutil.which("cc")


def compile_c(src: Path, out_dir: Path, name: str) -> Path:
    """Compile a single-file C program with the system compiler (gcc or cc with -O2 and -lm) into ``out_dir``/``name``;
    return the executable. RuntimeError where there is no compiler, CalledProcessError where it fails."""
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler (gcc or cc) on PATH")
    exe = out_dir / name
    subprocess.run([cc, "-O2", "-o", str(exe), str(src), "-lm"], check=True, capture_output=True)
    return exe


#: what replaces the external program's last print (4 decimals of two states): all 12 states in full precision
_FULL_STATE_PRINT = 'printf("final_state"); for (int i_ = 0; i_ < 12; i_++) printf(" %.17g", x[i_]); printf("\\n");'


def full_precision_copy(src: Path, out_dir: Path) -> Path:
    """A copy of the external program in ``out_dir`` (the original is never changed) whose ``printf("final ...")``
    prints the line ``final_state`` and its 12 states ``x[0..11]`` with ``%.17g`` instead; the program as it is
    where it prints that line already. ValueError where it has neither (not the program this bench expects)."""
    text = src.read_text(errors="replace")
    if not re.search(r"final_state", text):
        text, n = re.subn(r'printf\(\s*"final[^;]*;', lambda m: _FULL_STATE_PRINT, text, count=1)
        if n == 0:
            raise ValueError(f'{src.name} has no printf("final ...") to print its final state in full')
    out_dir.mkdir(parents=True, exist_ok=True)
    dst = out_dir / src.name
    dst.write_text(text)
    return dst


@dataclass(frozen=True)
class CRun:
    """One run of a compiled C program: its cost per plant step (ns) and its final state (eta, nu; SI), None
    where it prints none."""

    ns_per_step: float
    final_state: tuple[float, ...] | None


def run_c(exe: Path, steps: int) -> CRun:
    """Run a compiled C program for ``steps`` plant steps and read its ``final_state`` and ``ns_per_step`` lines
    (RuntimeError where the latter is missing)."""
    out = subprocess.run([str(exe), str(steps)], check=True, capture_output=True, text=True, timeout=600).stdout
    m = re.search(r"^ns_per_step\s+(\S+)\s*$", out, re.M)
    if m is None:
        raise RuntimeError(f"unexpected output of {exe.name} (no ns_per_step line): {out[-200:]!r}")
    f = re.search(r"^final_state((?:[ \t]+\S+){12})\s*$", out, re.M)
    return CRun(float(m.group(1)), tuple(float(v) for v in f.group(1).split()) if f else None)


def state_difference(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """The largest absolute difference between two final states (inf where either is not finite)."""
    diffs = [abs(x - y) for x, y in zip(a, b, strict=True)]
    return max(diffs) if all(d == d and d != float("inf") for d in diffs) else float("inf")


def _first_line(exc: BaseException) -> str:
    """An error's first line, with a compiler's first message where it has one."""
    err = getattr(exc, "stderr", None)
    text = (err.decode("utf-8", "replace") if isinstance(err, bytes) else err or "").strip() or str(exc)
    return " ".join(text.splitlines()[0].split())[:300]


def run_bench(c_ref: Path | None = None, repeats: int = 5,
              console: Console | None = None, reproduce: bool = True) -> dict[str, float | str]:
    """Measure the figures of the module docstring, printing each block to ``console`` as it comes under the CPU
    it was measured on, and return them by key (s, ns per plant step, us per call, ratios; :data:`TARGETS` names
    the checked ones; ``cpu`` and ``cpu_flags``: the CPU's model and its vector flags, strings). ``c_ref``: the
    external C program the C reference is checked against (default: see :func:`find_external_reference`);
    timings are the best (``Controller.step``: the median) of ``repeats``. ``reproduce``: time a whole
    ``marinesmc reproduce`` from an empty cache and again warm (about 1.5 minutes on 2 cores)."""
    if c_ref is not None and not Path(c_ref).is_file():
        raise ScenarioError("--c-ref", f"{c_ref}: {'not a regular file' if Path(c_ref).exists() else 'no such file'}")
    work = Path(tempfile.mkdtemp(prefix="marinesmc-bench-"))
    try:
        return _run_bench(work, c_ref, repeats, console or Console(highlight=False, soft_wrap=True), reproduce)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _run_bench(work: Path, c_ref: Path | None, repeats: int, con: Console, reproduce: bool = True
               ) -> dict[str, float | str]:
    """:func:`run_bench`, building the C programs in ``work``."""
    from marinesmc.sim.build import build
    from marinesmc.sim.runner import run_built

    def say(msg: str) -> None:
        con.print(msg, markup=False)

    cpu = cpu_description()

    def block(title: str) -> None:  # every block of figures names the CPU it is measured on
        say(f"{title} -- CPU: {cpu}")

    figures: dict[str, float | str] = {"cpu": cpu_model(), "cpu_flags": " ".join(cpu_vector_flags())}
    say(f"marinesmc {__version__} bench (python {sys.version.split()[0]}; {usable_cores()} usable cores; "
        f"CPU: {cpu})")

    # the C programs, built and tried first: a --c-ref that does not build and run is refused before anything is
    # measured (the C reference, where it cannot, only skips the ratios; an external program found by default,
    # only the agreement)
    cc = c_compiler()
    c_exe = None
    if cc is None:
        say("no C compiler (gcc or cc) on PATH: ratios to C skipped")
    else:
        try:
            c_exe = compile_c(C_REFERENCE, work, "rov6_fsmc_fdo")
            run_c(c_exe, 1000)
        except (RuntimeError, OSError, subprocess.SubprocessError) as exc:  # e.g. a noexec temporary folder
            say(f"C reference {C_REFERENCE.name} could not be built or run: {_first_line(exc)}; ratios skipped")
            c_exe = None
    ext_src = find_external_reference(c_ref)
    ext_exe = None
    if ext_src is not None:
        stage = "be built"
        try:
            ext_exe = compile_c(full_precision_copy(ext_src, work / "external-src"), work, "external")
            stage = "run"
            if run_c(ext_exe, 1000).final_state is None:
                raise RuntimeError("no final_state line in its output")
        except (RuntimeError, ValueError, OSError, subprocess.SubprocessError) as exc:
            if c_ref is not None:
                raise ScenarioError("--c-ref", f"{c_ref} could not {stage}: {_first_line(exc)}") from None
            say(f"external program {ext_src} could not {stage}: {_first_line(exc)}; agreement not checked")
            ext_exe = None
    if c_exe is not None:
        block(f"C programs ({Path(cc or 'cc').name} -O2; {C_STEPS} plant steps each)")
        ours = run_c(c_exe, C_STEPS)
        if ours.final_state is None:
            raise RuntimeError(f"{C_REFERENCE.name} printed no final_state line")
        say(f"  C reference (the denominator of every ratio to C): {C_REFERENCE.name}, packaged with marinesmc")
        if ext_exe is not None and ext_src is not None:
            theirs = run_c(ext_exe, C_STEPS)
            assert theirs.final_state is not None  # checked on its trial run
            diff = state_difference(ours.final_state, theirs.final_state)
            ok = diff <= C_AGREEMENT_TOL
            figures["c_reference_agreement"] = 1.0 if ok else 0.0
            figures["c_reference_max_abs_diff"] = diff
            say(f"  agreement with the external program {ext_src} (its final print patched to all 12 states in full "
                f"precision, in a copy): largest |difference| of the final state {diff:.3g} (<= "
                f"{C_AGREEMENT_TOL:g}): {'pass' if ok else 'FAIL'}")
        else:
            say(f"  no external program at hand ({EXTERNAL_NAME}: --c-ref PATH or $MARINESMC_C_REF): agreement not "
                "checked")

    # 1. compile cost: cold (empty cache) and warm cache, each in a fresh process
    block("compile cost")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = _subprocess_seconds(env)
        warm = _subprocess_seconds(env)
        figures["compile_cold_s"] = cold
        figures["compile_warm_cache_s"] = warm
        say(f"  first use of one scenario (rov6-pid-station), empty numba cache (import + compile + 10 ms run): "
            f"{cold:8.2f} s")
        say(f"  first use, numba cache warm  (import + load   + 10 ms run): {warm:8.2f} s")
        edit = plugin_edit_seconds(env, work)
        figures["plugin_edit_rerun_s"] = edit
        say(f"  a plugin controller edited, then `marinesmc run` of its scenario (6-DOF ROV, 1 s; fresh process, "
            f"the library's kernels cached): {edit:8.2f} s")
    if reproduce:
        block(f"marinesmc reproduce (every default study and scenario; {usable_cores()} usable cores)")
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            r_cold = reproduce_seconds(env, work / "reproduce-cold")
            shutil.rmtree(work / "reproduce-cold", ignore_errors=True)
            r_warm = reproduce_seconds(env, work / "reproduce-warm")
            shutil.rmtree(work / "reproduce-warm", ignore_errors=True)
        figures["reproduce_cold_s"] = r_cold
        figures["reproduce_warm_s"] = r_warm
        say(f"  empty numba cache (compile, runs, figures, report): {r_cold:8.2f} s")
        say(f"  numba cache warm:                                   {r_warm:8.2f} s")
    else:
        say("marinesmc reproduce: not timed (--no-reproduce)")
    with tempfile.TemporaryDirectory() as cache:
        ok, bad, got = allocation_guard(dict(os.environ, NUMBA_CACHE_DIR=cache))
    figures["allocation_guard"] = 1.0 if ok else 0.0
    n_k = len(got.get("kernels", {}))
    allocs = ", ".join(f"{name}: {a} / {b}" for name, (a, b) in got.get("loop_allocs", []))
    block("allocation guard")
    say(f"  {n_k} compiled kernels' LLVM IR read; arrays allocated by the loop for 5 / 100 steps: "
        f"{allocs or '-'}: {'pass' if ok else 'FAIL'}")
    for line in bad:
        say(f"  {line}")

    # 2. the loops, timed interleaved with the C programs (best of `repeats`, so that machine noise hits all
    # alike)
    c_workload = {"timing.log_every": 100, "disturbance.channels": {},
                  "reference.channels.z": {"terms": [{"amplitude": 2.0, "frequency": 0.1}]},
                  "reference.channels.phi.terms": [{"amplitude": 0.2, "frequency": 0.1}],
                  "reference.channels.psi.terms": [{"amplitude": 0.2, "frequency": 0.1}]}
    loops = {
        "rov6-pid-station (PID, 100 s, fully logged)": load_scenario("rov6-pid-station"),
        "zhou2024-case2 FSMC-FDO (100 s, fully logged)": load_study("zhou2024-case2")[0],
        "zhou2024-case2 FSMC-FDO (100 s, every 100th sample logged)":
            load_study("zhou2024-case2", {"timing.log_every": 100})[0],
        "the C reference's own workload in our loop (no disturbance, its reference)":
            load_study("zhou2024-case2", c_workload)[0],
    }
    built = {k: build(sc) for k, sc in loops.items()}
    for b in built.values():
        run_built(b)  # compiled (or loaded) before timing
    best = {k: float("inf") for k in built}
    best_total = float("inf")
    c_best = ext_best = float("inf")
    pid = loops["rov6-pid-station (PID, 100 s, fully logged)"]
    for _ in range(repeats):
        if c_exe is not None:
            c_best = min(c_best, run_c(c_exe, C_STEPS).ns_per_step)
        if ext_exe is not None:
            ext_best = min(ext_best, run_c(ext_exe, C_STEPS).ns_per_step)
        for k, b in built.items():
            best[k] = min(best[k], run_built(b).provenance["wall_time_s"] / (b.n_steps * b.n_sub))
        t0 = time.perf_counter()
        simulate(pid)
        best_total = min(best_total, time.perf_counter() - t0)
    pid_key = next(iter(built))
    b = built[pid_key]
    figures.update(rov6_pid_loop_s=best[pid_key] * b.n_steps * b.n_sub, rov6_pid_simulate_s=best_total)
    block(f"loop cost (best of {repeats})")
    say(f"  rov6-pid-station, 100 s at 1 ms, fully logged: compiled loop {figures['rov6_pid_loop_s']:.3f} s, "
        f"whole simulate() {best_total:.3f} s")
    to_c = f"; x C: per step of {C_REFERENCE.name}" if c_exe is not None else ""
    say(f"  per plant step (1 ms RK4; controller and observer every step){to_c}:")
    for k, v in best.items():
        ns = 1e9 * v
        figures[k] = ns
        ratio = f"   {ns / c_best:5.2f} x C" if c_exe is not None else ""
        say(f"    {k:76s} {ns:7.0f} ns{ratio}")
    if c_exe is not None:
        figures["c_ref_ns_per_step"] = c_best
        say(f"    {'C reference ' + C_REFERENCE.name + ' (FSMC-FDO step, no logging)':76s} {c_best:7.0f} ns")
        if ext_exe is not None and ext_src is not None:
            figures["external_c_ns_per_step"] = ext_best
            say(f"    {'external program ' + ext_src.name + ' (the same workload; not a denominator)':76s} "
                f"{ext_best:7.0f} ns   {ext_best / c_best:5.2f} x C")
        ratio = 1e9 * best["zhou2024-case2 FSMC-FDO (100 s, every 100th sample logged)"] / c_best
        full = 1e9 * best["zhou2024-case2 FSMC-FDO (100 s, fully logged)"] / c_best
        figures["ratio_case2_fsmc_fdo_vs_c"] = ratio
        figures["ratio_case2_fsmc_fdo_fully_logged_vs_c"] = full
        say(f"  ratio zhou2024-case2 FSMC-FDO loop / C reference {C_REFERENCE.name} = {ratio:.2f} (target <= "
            f"{TARGETS['loop / C (zhou2024-case2 FSMC-FDO, every 100th sample logged)'].strict:g}; the C program "
            f"logs nothing, so this is the run logging every 100th sample; fully logged: {full:.2f})")

    # 3. the runtime controller: median cost of Controller.step from Python (FSMC-FDO; on the BlueROV2,
    # SMC-TDE with its 8 thrusters, which adds the allocation and PWM)
    import statistics

    import numpy as np

    block(f"Controller.step from Python (median of {repeats} x 2000 calls)")
    for label, sid in (("zhou2024-case2 FSMC-FDO", "zhou2024-case2.fsmc-fdo"),
                       ("tugal2022-circle SMC-TDE (8 thrusters, PWM)", "tugal2022-circle.smc-tde")):
        ctrl = Controller.from_scenario(sid)
        eta, nu = np.full(ctrl.n, 0.05), np.full(ctrl.n, 0.01)
        for k in range(200):
            ctrl.step(k * ctrl.Tc, eta, nu)
        samples = []
        for _ in range(repeats):
            ctrl.reset()
            t0 = time.perf_counter()
            for k in range(2000):
                ctrl.step(k * ctrl.Tc, eta, nu)
            samples.append((time.perf_counter() - t0) / 2000)
        us = 1e6 * statistics.median(samples)
        figures[f"controller_step_us {label}"] = us
        per_c = f" = {1e3 * us / c_best:5.1f} C steps" if c_exe is not None else ""
        say(f"  {label}: {us:6.1f} us per call{per_c}")
    if c_exe is not None:
        figures["controller_step_over_c"] = 1e3 * float(figures[
            "controller_step_us tugal2022-circle SMC-TDE (8 thrusters, PWM)"]) / c_best

    # 3b. study throughput: a Monte Carlo study through one pool on every core, its start-up apart
    cores = usable_cores()
    tp = throughput(jobs=cores)
    figures.update(throughput_vehicle_steps_per_s=tp.rate, throughput_startup_s=tp.startup_s,
                   throughput_runs_s=tp.runs_s, throughput_with_startup_vehicle_steps_per_s=tp.rate_with_startup)
    block(f"study throughput, tugal2022-circle-mc ({tp.runs} runs, {tp.vehicle_steps / 1e6:.1f} M vehicle-steps, "
          f"one pool of {tp.jobs} workers)")
    say(f"  start-up (workers started, kernels compiled or loaded into each): {tp.startup_s:6.2f} s")
    limit = ""
    if c_exe is not None:  # the physical limit: one C loop per core
        figures["throughput_over_c_limit"] = frac = tp.rate * c_best * 1e-9 / cores
        limit = (f", {frac:.2f} of one C loop per core ({cores} x {C_REFERENCE.name} = "
                 f"{cores / (c_best * 1e-9) / 1e6:.2f} M/s)")
    say(f"  steady, the {tp.runs} runs on warm workers (best of {tp.passes} passes): {tp.runs_s:6.2f} s, "
        f"{tp.rate / 1e6:.3f} M vehicle-steps/s{limit}")
    say(f"  with the start-up (and one pass): {tp.startup_s + tp.runs_s:6.2f} s, "
        f"{tp.rate_with_startup / 1e6:.3f} M vehicle-steps/s")

    # 3c. a Python controller's loop around the user's code, per control period (BlueROV2 at 50 Hz)
    us = python_loop_us()
    figures["python_controller_loop_us"] = us
    block("Python controller (controller.kind = python)")
    say(f"  the loop around the user's code: {us:6.1f} us per control period (bluerov2-pid-station, 50 Hz, 20 "
        "plant steps per period)")

    # 3d. the benchmark suite: one task's held-out evaluation (PID, 8 draws) on every core
    runs_s, n_runs, wall = benchmark_throughput(jobs=cores)
    figures["benchmark_runs_per_s"] = runs_s
    block("benchmark suite")
    say(f"  rov-station-waves evaluation ({n_runs} runs on {cores} cores): {runs_s:.2f} runs/s ({wall:.2f} s)")

    # 4. fractional memory: Tan S2 (AFONFTSMC + NLDO) over 200 s at 10 ms, full history vs windows
    frac_memory = {"full memory": None, "30 s window": 30.0, "10 s window": 10.0, "1 s window": 1.0}
    fb = {k: build(load_scenario("tan2025-s2.afonftsmc", {"timing.duration": 200.0, "preset.memory": m}))
          for k, m in frac_memory.items()}
    for b in fb.values():
        run_built(b)
    fbest = {k: float("inf") for k in fb}
    for _ in range(repeats):
        for k, b in fb.items():
            fbest[k] = min(fbest[k], run_built(b).provenance["wall_time_s"])
    block(f"tan2025-s2 AFONFTSMC + NLDO, 200 s at 10 ms (20 000 control steps, 6 fractional sums per step; best of "
          f"{repeats})")
    for k, v in fbest.items():
        figures[f"tan2025_s2_200s_{k.replace(' ', '_')}_s"] = v
        say(f"  {k:12s} {v:7.3f} s   ({1e6 * v / 20000:6.1f} us per control step)")
    r = fbest["full memory"] / fbest["10 s window"]
    figures["tan2025_full_over_10s_window"] = r
    figures["tan2025_full_over_30s_window"] = r30 = fbest["full memory"] / fbest["30 s window"]
    say(f"  full / 30 s window = {r30:.2f}, full / 10 s window = {r:.2f}, "
        f"full / 1 s window = {fbest['full memory'] / fbest['1 s window']:.2f}")

    # 5. thrust allocation: one pass of the 8-thruster chain per control step, pinv and constrained
    block(f"thruster chain, 8 thrusters (BlueROV2 Heavy, ideal model; best of {repeats})")
    for alloc in ("pinv", "constrained"):
        us, frac_sat = allocation_cost(alloc, repeats=repeats)
        figures[f"allocation_us_{alloc}"] = us
        say(f"  {alloc} allocation: {us:.3f} us per control step ({100 * frac_sat:.0f} % of the wrenches saturate "
            "a thruster)")
    # 6. the batched Gymnasium environment (64 copies of bluerov2-pid-circle, 33 plant steps per env step),
    # in fresh processes: the bridge sits above this layer, and gymnasium is an optional extra
    block("Gymnasium environment, bluerov2-pid-circle (33 plant steps per environment step, random actions)")
    for procs in sorted({1, cores}):
        got = gym_env_steps(64, procs)
        if got is None:
            say("  gymnasium is not installed (pip install 'marinesmc[gym]'): skipped")
            break
        rate, batched = got
        way = "batched, one compiled call per step" if batched else "stepped one copy after the other"
        say(f"  64 copies in {procs} process{'es' if procs > 1 else ''} ({way}): {rate:9,.0f} env-steps/s")
        if procs == cores:
            figures["gym_env_steps_per_s"] = rate
    return figures


@njit(cache=True, _nrt=False)
def _chain_passes(tp, taus, out, u_raw, f, pwm, xs, ws) -> int:
    """The thruster chain on each row of ``taus`` (a compiled loop, so that the time is the kernel's);
    returns how many passes saturated a thruster."""
    n_sat = 0
    for k in range(taus.shape[0]):
        if thrusters_apply(tp, taus[k], out, u_raw, f, pwm, xs, ws):
            n_sat += 1
    return n_sat


def allocation_cost(allocation: str, n_calls: int = 20000, repeats: int = 5, seed: int = 0) -> tuple[float, float]:
    """(us per pass, fraction saturated) of the BlueROV2 Heavy's 8-thruster chain (allocation, limits, PWM,
    thrust; ideal model, f_max 40 N) with ``allocation`` "pinv" or "constrained", over ``n_calls`` random body
    wrenches (N, N m; about half of them beyond a thruster's range); the best of ``repeats``."""
    import numpy as np

    from marinesmc.stages import thrusters as TH

    T = TH.allocation_matrix(TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS)
    tp = TH.pack(T, 40.0, TH.MODEL_IDEAL, allocation=TH.ALLOCATIONS[allocation])
    scale = [60.0, 60.0, 60.0, 6.0, 6.0, 10.0]
    taus = np.random.default_rng(seed).normal(0.0, scale, size=(n_calls, 6))
    m = 8
    args = (np.zeros(6), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(TH.XS_PER_THRUSTER * m), np.zeros((m + 6, m)))
    n_sat = _chain_passes(tp, taus[:10], *args)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        n_sat = _chain_passes(tp, taus, *args)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / n_calls, n_sat / n_calls


def verdicts(figures: dict[str, float | str],
             lenient: bool = False) -> list[tuple[str, float | None, Target, bool | None]]:
    """(target name, value or None where not measured, target, met: True/False, None where not measured)."""
    out = []
    for name, tgt in TARGETS.items():
        raw = figures.get(tgt.figure)
        v = None if raw is None else float(raw)
        out.append((name, v, tgt, None if v is None else tgt.met(v, lenient)))
    return out


def report_targets(figures: dict[str, float | str], console: Console, lenient: bool = False) -> bool:
    """Print every figure against its target, under the CPU the figures name (``cpu``, ``cpu_flags``; this
    machine's where they have none); return whether every checked one is met (a figure not measured fails a
    strict check and is skipped by a lenient one; an ``optional`` one is skipped by both)."""
    ok = True
    if "cpu" in figures:
        cpu = f"{figures['cpu']} [{figures.get('cpu_flags') or 'no vector flags known'}]"
    else:
        cpu = cpu_description()
    console.print(f"targets ({'lenient' if lenient else 'strict'}) -- CPU: {cpu}:", markup=False)
    width = max(len(name) for name in TARGETS)
    for name, v, tgt, met in verdicts(figures, lenient):
        lim = tgt.lenient if lenient else tgt.strict
        rel = "<=" if tgt.upper else ">="
        if tgt.passfail:
            shown, want = ("-" if v is None else ("pass" if v else "FAIL")), "pass"
        else:
            shown, want = ("-" if v is None else f"{v:.3g}"), f"{rel} {lim:.3g} {tgt.unit}".rstrip()
        verdict = "not measured" if met is None else ("met" if met else "MISSED")
        if not tgt.checked:
            verdict += " (not checked)"
        elif met is None and tgt.optional:
            verdict += " (skipped)"
        elif met is False or (met is None and not lenient):
            ok = False
        console.print(f"  {name:{width}s} {shown:>8s}  target {want:16s} {verdict}", markup=False)
    return ok
