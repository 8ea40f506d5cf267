"""Environment steps per second of marinesmc.bridges.gym, single and vectorised (a benchmark, not a test).

    python examples/gym_speed.py                      # bluerov2-pid-circle and tugal2022-circle.smc-tde
    python examples/gym_speed.py --steps 5000 --num-envs 8

For each scenario it times, after a warm-up (compilation, plant building):

- ``loop``: Plant + Controller stepped by hand (the floor: what the environment wraps);
- ``env``: TrackingEnv.step with a zero residual (resetting at each episode's end);
- ``vector``: TrackingVectorEnv.step with N copies (seeds 0 .. N-1) stepped one after the other
  (``batched=False``), counted as N environment steps per call;
- ``batched``: the same N copies stepped in one compiled call per step (the default where copies allow it).

It prints the CPU model (from /proc/cpuinfo where there is one) and the best of ``--repeats`` runs.
Everything runs in one process on one core; ``marinesmc bench`` also times the batched environment split over
every core (one process per core).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import marinesmc
import marinesmc.bridges.gym as mg
from marinesmc.scenario.ids import load_runs


def cpu_model() -> str:
    """The CPU's model name (with family/model where the name is terse) and the logical CPUs."""
    info: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                k, _, v = line.partition(":")
                info.setdefault(k.strip(), v.strip())
    except OSError:
        pass
    name = info.get("model name") or platform.processor() or platform.machine()
    if "cpu family" in info and "model" in info:
        name += f" (family {info['cpu family']}, model {info['model']})"
    return f"{name}, {os.cpu_count()} logical CPUs"


def loop_rate(sc: marinesmc.Scenario, steps: int) -> float:
    p, c = marinesmc.Plant(sc), marinesmc.Controller.from_scenario(sc)
    m = p.reset()
    c.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        if p.done:
            m = p.reset()
            c.reset()
        cmd = c.step(m.t, m.eta, m.nu)
        m = p.step(cmd.tau_limited)
    return steps / (time.perf_counter() - t0)


def env_rate(sc: marinesmc.Scenario, steps: int) -> float:
    env = mg.TrackingEnv(sc)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(5):  # warm-up
        env.step(a)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector_rate(sc: marinesmc.Scenario, steps: int, n: int, batched: bool) -> float:
    venv = mg.TrackingVectorEnv(sc, num_envs=n, batched=batched)
    venv.reset(seed=0)
    a = np.zeros(venv.action_space.shape, dtype=np.float32)
    for _ in range(5):
        venv.step(a)
    calls = max(1, steps // n)
    t0 = time.perf_counter()
    for _ in range(calls):
        venv.step(a)  # next-step autoreset at each episode's end
    return calls * n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=3000, help="environment steps per measurement")
    ap.add_argument("--num-envs", type=int, default=64, help="copies in the vector environment")
    ap.add_argument("--repeats", type=int, default=3, help="repeats per measurement (the best is printed)")
    ap.add_argument("--scenario", action="append", help="scenario or study run id (repeatable)")
    args = ap.parse_args()
    ids = args.scenario or ["bluerov2-pid-circle", "tugal2022-circle.smc-tde"]
    print(f"CPU: {cpu_model()}; Python {platform.python_version()}, marinesmc {marinesmc.__version__}")
    n = args.num_envs
    print(f"{'scenario':28s} {'loop steps/s':>13s} {'env steps/s':>12s} {f'vector N={n} steps/s':>20s} "
          f"{f'batched N={n} steps/s':>21s}")
    for ident in ids:
        runs = load_runs(ident)
        sc = runs[0] if runs else marinesmc.load_scenario(ident)
        loop_rate(sc, 50)  # compile and load everything once
        env_rate(sc, 50)
        best = max  # the best of a few repeats: the least disturbed by other load on the machine
        lr = best(loop_rate(sc, args.steps) for _ in range(args.repeats))
        er = best(env_rate(sc, args.steps) for _ in range(args.repeats))
        vr = best(vector_rate(sc, args.steps, n, False) for _ in range(args.repeats))
        br = best(vector_rate(sc, 4 * args.steps, n, True) for _ in range(args.repeats))
        print(f"{ident:28s} {lr:13.0f} {er:12.0f} {vr:20.0f} {br:21.0f}")


if __name__ == "__main__":
    main()
