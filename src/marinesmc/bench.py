"""Benchmarks printed by ``marinesmc bench`` (never asserted by tests).

Figures:

* compile cost of the closed loop on first use (fresh, empty numba cache, in a subprocess) and
  with the numba cache warm (second subprocess on the same cache), both including the import;
* the 100 s run of the 6-DOF ROV under PID at a 1 ms plant step, fully logged
  (``rov6-pid-station``): wall time of the compiled loop and of the whole ``simulate`` call;
* per-step cost against the C reference ``shared/bench/rov6_ref.c`` compiled with ``gcc -O2``
  and run in the same invocation (the ratio is the figure to read, not the absolute times).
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


def c_reference_ns(src: Path, steps: int = 2_000_000) -> tuple[float, str]:
    """Compile the C reference with gcc -O2 and return (ns per step, its sanity line)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise RuntimeError("no C compiler (gcc) on PATH")
    with tempfile.TemporaryDirectory() as d:
        exe = Path(d) / "rov6_ref"
        subprocess.run([cc, "-O2", "-o", str(exe), str(src), "-lm"], check=True, capture_output=True)
        best = float("inf")
        line = ""
        for _ in range(3):
            out = subprocess.run([str(exe), str(steps)], check=True, capture_output=True, text=True).stdout
            ns = float(re.search(r"ns_per_step ([0-9.]+)", out).group(1))
            best = min(best, ns)
            line = out.splitlines()[0]
        return best, line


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
    say(f"first use, empty numba cache (import + compile + 10 ms run): {cold:8.2f} s")
    say(f"first use, numba cache warm  (import + load   + 10 ms run): {warm:8.2f} s")

    # 2. the 100 s ROV PID run at a 1 ms step, fully logged
    sc = marinesmc.load_scenario("rov6-pid-station")
    b = build(sc)
    run_built(b)  # make sure it is compiled in this process
    best_loop = best_total = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = marinesmc.simulate(sc)
        best_total = min(best_total, time.perf_counter() - t0)
        best_loop = min(best_loop, res.provenance["wall_time_s"])
    steps = b.n_steps * b.n_sub
    ns_step = 1e9 * best_loop / steps
    figures.update(rov6_pid_loop_s=best_loop, rov6_pid_simulate_s=best_total, rov6_pid_ns_per_step=ns_step)
    say(f"rov6-pid-station, 100 s at 1 ms ({steps} RK4 steps, {len(res.t)} logged rows):")
    say(f"  compiled loop {best_loop:8.3f} s   whole simulate() {best_total:8.3f} s   "
              f"{ns_step:8.0f} ns/step (best of {repeats})")

    # 3. the C reference, same invocation
    src = find_c_reference(c_ref)
    if src is None:
        say("C reference rov6_ref.c not found (give --c-ref PATH or set MARINESMC_C_REF); ratio skipped")
        return figures
    try:
        c_ns, line = c_reference_ns(src)
    except (RuntimeError, subprocess.CalledProcessError, AttributeError) as exc:
        say(f"C reference could not be built or run: {exc}; ratio skipped")
        return figures
    figures["c_ref_ns_per_step"] = c_ns
    figures["ratio_rov6_pid_vs_c_fsmc"] = ns_step / c_ns
    say(f"C reference {src} (gcc -O2, FSMC-FDO step): {c_ns:8.0f} ns/step   [{line}]")
    say(f"ratio  marinesmc PID loop / C FSMC-FDO loop = {ns_step / c_ns:6.2f}  "
              "(the C step does more work: FSMC law, 6x6 solve, FDO)")
    return figures
