"""Benchmarks printed by ``marinesmc bench`` (never asserted by tests).

Figures:

* compile cost of the closed loop on first use (fresh, empty numba cache, in a subprocess) and
  with the numba cache warm (second subprocess on the same cache), both including the import;
* the 100 s run of the 6-DOF ROV under PID at a 1 ms plant step, fully logged
  (``rov6-pid-station``): wall time of the compiled loop and of the whole ``simulate`` call;
* per plant step: the Zhou & Mu case-2 FSMC-FDO loop (fully logged, and logging every 100th
  sample), and the C reference's own workload (its reference, no disturbance) in our loop,
  against ``shared/bench/rov6_ref.c`` compiled with ``gcc -O2``, timed interleaved in the same
  invocation (best of ``repeats``; the ratio is the figure to read, not the absolute times).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console

_COMPILE_SNIPPET = r"""
import time
t0 = time.perf_counter()
import marinesmc
r = marinesmc.simulate("rov6-pid-station", {"timing.duration": 0.01})
print("SECONDS", time.perf_counter() - t0)
"""


def _subprocess_seconds(env: dict[str, str]) -> float:
    out = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env, capture_output=True, text=True,
                         check=True)
    m = re.search(r"SECONDS ([0-9.eE+-]+)", out.stdout)
    if not m:  # pragma: no cover - the snippet always prints
        raise RuntimeError(out.stdout + out.stderr)
    return float(m.group(1))


def find_c_reference(path: Path | None = None) -> Path | None:
    """Locate rov6_ref.c: the given path, $MARINESMC_C_REF, or shared/bench beside a parent folder."""
    if path is not None:
        return path if path.exists() else None
    env = os.environ.get("MARINESMC_C_REF")
    if env and Path(env).exists():
        return Path(env)
    for base in [Path.cwd(), *Path.cwd().parents, Path(__file__).resolve().parent, *Path(__file__).resolve().parents]:
        for cand in (base / "shared" / "bench" / "rov6_ref.c", base.parent / "shared" / "bench" / "rov6_ref.c"):
            if cand.exists():
                return cand
    return None


def compile_c_reference(src: Path) -> Path:
    """Compile the C reference with gcc -O2 into a temporary directory; return the executable."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise RuntimeError("no C compiler (gcc) on PATH")
    exe = Path(tempfile.mkdtemp(prefix="marinesmc-bench-")) / "rov6_ref"
    subprocess.run([cc, "-O2", "-o", str(exe), str(src), "-lm"], check=True, capture_output=True)
    return exe


def run_c_reference(exe: Path, steps: int) -> tuple[float, str]:
    """Run the compiled reference; (ns per step, its sanity line)."""
    out = subprocess.run([str(exe), str(steps)], check=True, capture_output=True, text=True).stdout
    m = re.search(r"ns_per_step ([0-9.]+)", out)
    if m is None:
        raise RuntimeError(f"unexpected output of the C reference: {out!r}")
    return float(m.group(1)), out.splitlines()[0]


def run_bench(c_ref: Path | None = None, repeats: int = 5, console: Console | None = None) -> dict[str, float]:
    import marinesmc
    from marinesmc.simulate import build, run_built

    con = console or Console(highlight=False, soft_wrap=True)

    def say(msg: str) -> None:
        con.print(msg, markup=False)

    figures: dict[str, float] = {}
    say(f"marinesmc {marinesmc.__version__} bench (python {sys.version.split()[0]})")

    # 1. compile cost: cold (empty cache) and warm cache, each in a fresh process
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = _subprocess_seconds(env)
        warm = _subprocess_seconds(env)
    figures["compile_cold_s"] = cold
    figures["compile_warm_cache_s"] = warm
    say(f"first use of one scenario (rov6-pid-station), empty numba cache (import + compile + 10 ms run): "
        f"{cold:8.2f} s")
    say(f"first use, numba cache warm  (import + load   + 10 ms run): {warm:8.2f} s")

    # 2. the loops, timed interleaved with the C reference (best of `repeats`, so that machine
    # noise hits both alike)
    src = find_c_reference(c_ref)
    c_exe = None
    if src is None:
        say("C reference rov6_ref.c not found (give --c-ref PATH or set MARINESMC_C_REF); ratios skipped")
    else:
        try:
            c_exe = compile_c_reference(src)
        except (RuntimeError, subprocess.CalledProcessError) as exc:
            say(f"C reference could not be built: {exc}; ratios skipped")
    c_workload = {"timing.log_every": 100, "disturbance.channels": {},
                  "reference.channels.z": {"terms": [{"amplitude": 2.0, "frequency": 0.1}]},
                  "reference.channels.phi.terms": [{"amplitude": 0.2, "frequency": 0.1}],
                  "reference.channels.psi.terms": [{"amplitude": 0.2, "frequency": 0.1}]}
    loops = {
        "rov6-pid-station (PID, 100 s, fully logged)": marinesmc.load_scenario("rov6-pid-station"),
        "zhou2024-case2 FSMC-FDO (100 s, fully logged)": marinesmc.load_study("zhou2024-case2")[0],
        "zhou2024-case2 FSMC-FDO (100 s, every 100th sample logged)":
            marinesmc.load_study("zhou2024-case2", {"timing.log_every": 100})[0],
        "C reference's own workload in our loop (no disturbance, its reference)":
            marinesmc.load_study("zhou2024-case2", c_workload)[0],
    }
    built = {k: build(sc) for k, sc in loops.items()}
    for b in built.values():
        run_built(b)  # compiled (or loaded) before timing
    best = {k: float("inf") for k in built}
    best_total = float("inf")
    c_best = float("inf")
    c_line = ""
    pid = loops["rov6-pid-station (PID, 100 s, fully logged)"]
    for _ in range(repeats):
        if c_exe is not None:
            ns, c_line = run_c_reference(c_exe, 200_000)
            c_best = min(c_best, ns)
        for k, b in built.items():
            best[k] = min(best[k], run_built(b).provenance["wall_time_s"] / (b.n_steps * b.n_sub))
        t0 = time.perf_counter()
        marinesmc.simulate(pid)
        best_total = min(best_total, time.perf_counter() - t0)
    pid_key = next(iter(built))
    b = built[pid_key]
    figures.update(rov6_pid_loop_s=best[pid_key] * b.n_steps * b.n_sub, rov6_pid_simulate_s=best_total)
    say(f"rov6-pid-station, 100 s at 1 ms, fully logged: compiled loop {figures['rov6_pid_loop_s']:.3f} s, "
        f"whole simulate() {best_total:.3f} s (best of {repeats})")
    say("per plant step (1 ms RK4; controller and observer every step):")
    for k, v in best.items():
        ns = 1e9 * v
        figures[k] = ns
        ratio = f"   {ns / c_best:5.2f} x C" if c_exe is not None else ""
        say(f"  {k:70s} {ns:7.0f} ns{ratio}")
    if c_exe is not None:
        figures["c_ref_ns_per_step"] = c_best
        say(f"  {'C reference ' + src.name + ' (gcc -O2, FSMC-FDO step, no logging)':70s} {c_best:7.0f} ns   "
            f"[{c_line}]")
        ratio = 1e9 * best["zhou2024-case2 FSMC-FDO (100 s, every 100th sample logged)"] / c_best
        full = 1e9 * best["zhou2024-case2 FSMC-FDO (100 s, fully logged)"] / c_best
        figures["ratio_case2_fsmc_fdo_vs_c"] = ratio
        figures["ratio_case2_fsmc_fdo_fully_logged_vs_c"] = full
        say(f"ratio zhou2024-case2 FSMC-FDO loop / C reference = {ratio:.2f} (target <= 2; the C program logs "
            f"nothing, so this is the run logging every 100th sample; fully logged: {full:.2f})")

    # 3. the runtime controller: median cost of Controller.step from Python (FSMC-FDO; on the BlueROV2,
    # SMC-TDE with its 8 thrusters, which adds the allocation and PWM)
    import statistics

    import numpy as np

    for label, sid in (("zhou2024-case2 FSMC-FDO", "zhou2024-case2.fsmc-fdo"),
                       ("tugal2022-circle SMC-TDE (8 thrusters, PWM)", "tugal2022-circle.smc-tde")):
        ctrl = marinesmc.Controller.from_scenario(sid)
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
        say(f"Controller.step from Python, {label}: {us:6.1f} us per call (median of {repeats} x 2000)")

    # 4. fractional memory: Tan S2 (AFONFTSMC + NLDO) over 200 s at 10 ms, full history vs windows
    frac = {"full memory": None, "30 s window": 30.0, "10 s window": 10.0, "1 s window": 1.0}
    fb = {k: build(marinesmc.load_scenario("tan2025-s2.afonftsmc", {"timing.duration": 200.0,
                                                                      "preset.memory": m}))
          for k, m in frac.items()}
    for b in fb.values():
        run_built(b)
    fbest = {k: float("inf") for k in fb}
    for _ in range(repeats):
        for k, b in fb.items():
            fbest[k] = min(fbest[k], run_built(b).provenance["wall_time_s"])
    say("tan2025-s2 AFONFTSMC + NLDO, 200 s at 10 ms (20 000 control steps, 6 fractional sums per step):")
    for k, v in fbest.items():
        figures[f"tan2025_s2_200s_{k.replace(' ', '_')}_s"] = v
        say(f"  {k:12s} {v:7.3f} s   ({1e6 * v / 20000:6.1f} us per control step)")
    r = fbest["full memory"] / fbest["10 s window"]
    figures["tan2025_full_over_10s_window"] = r
    figures["tan2025_full_over_30s_window"] = fbest["full memory"] / fbest["30 s window"]
    say(f"  full / 30 s window = {figures['tan2025_full_over_30s_window']:.2f}, full / 10 s window = {r:.2f}, "
        f"full / 1 s window = {fbest['full memory'] / fbest['1 s window']:.2f} (target <= 3)")
    return figures
