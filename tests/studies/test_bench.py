"""marinesmc bench: the targets and the verdicts of --check, the C reference's output and the patch of the external
program's (the timings themselves are never asserted)."""

import io

import pytest
from rich.console import Console

from marinesmc._machine import cpu_description, cpu_model, cpu_name, cpu_vector_flags
from marinesmc.cli import main
from marinesmc.studies import bench
from marinesmc.studies.bench import TARGETS, report_targets, verdicts

GOOD = {"ratio_case2_fsmc_fdo_vs_c": 1.2, "controller_step_over_c": 20.0, "throughput_over_c_limit": 0.9,
        "allocation_guard": 1.0, "c_reference_agreement": 1.0, "compile_cold_s": 4.0,
        "tan2025_full_over_10s_window": 2.5, "allocation_us_constrained": 1.0, "python_controller_loop_us": 90.0,
        "gym_env_steps_per_s": 40000.0, "plugin_edit_rerun_s": 2.0, "reproduce_cold_s": 30.0,
        "reproduce_warm_s": 10.0}


def _check(figures, lenient=False):
    return report_targets(figures, Console(file=io.StringIO()), lenient=lenient)


def test_every_target_has_its_figure_and_met_figures_pass():
    names = [v[0] for v in verdicts(GOOD)]
    assert names == list(TARGETS)
    assert {t.figure for t in TARGETS.values()} == set(GOOD)
    assert all(t.checked for t in TARGETS.values())
    assert _check(GOOD) and _check(GOOD, lenient=True)


def test_a_missed_target_fails_strict_and_only_a_grossly_missed_one_lenient():
    slow = dict(GOOD, ratio_case2_fsmc_fdo_vs_c=2.0)
    assert not _check(slow) and _check(slow, lenient=True)
    assert not _check(dict(GOOD, ratio_case2_fsmc_fdo_vs_c=6.0), lenient=True)
    low = dict(GOOD, throughput_over_c_limit=0.6)  # throughput is a lower bound
    assert not _check(low) and _check(low, lenient=True)
    assert not _check(dict(GOOD, throughput_over_c_limit=0.1), lenient=True)
    cold = dict(GOOD, compile_cold_s=9.0, tan2025_full_over_10s_window=4.9)  # checked, strict and lenient
    assert not _check(cold) and _check(cold, lenient=True)
    assert not _check(dict(GOOD, compile_cold_s=61.0), lenient=True)
    assert not _check(dict(GOOD, tan2025_full_over_10s_window=6.5), lenient=True)
    assert not _check(dict(GOOD, allocation_guard=0.0), lenient=True)  # the guard is never lenient
    assert not _check(dict(GOOD, c_reference_agreement=0.0), lenient=True)  # nor the agreement


def test_a_figure_not_measured_fails_strict_and_is_skipped_lenient():
    no_c = {k: v for k, v in GOOD.items() if k not in ("ratio_case2_fsmc_fdo_vs_c", "controller_step_over_c",
                                                       "throughput_over_c_limit", "c_reference_agreement")}
    assert not _check(no_c) and _check(no_c, lenient=True)


def test_the_agreement_with_the_external_program_is_skipped_where_there_is_none():
    """Users have no external program: the agreement is optional, skipped by the strict check too."""
    no_ext = {k: v for k, v in GOOD.items() if k != "c_reference_agreement"}
    out = io.StringIO()
    assert report_targets(no_ext, Console(file=out, width=300)) and _check(no_ext, lenient=True)
    assert "not measured (skipped)" in out.getvalue()


def test_cpu_name_names_the_vector_extension():
    assert any(x in cpu_name() for x in ("AVX-512", "AVX2", "no AVX2"))


def test_the_cpu_description_names_the_model_and_its_vector_flags():
    flags = cpu_vector_flags()
    assert all(f in bench.cpu_description() for f in flags) and cpu_description().startswith(cpu_model())
    assert all(f.startswith("avx512") or f in ("avx", "avx2", "fma", "asimd", "sve", "sve2") for f in flags)
    if "AVX-512" in cpu_name():
        assert "avx512f" in flags


def test_the_targets_name_the_cpu_of_the_figures():
    out = io.StringIO()
    report_targets(dict(GOOD, cpu="Some CPU", cpu_flags="avx2 avx512f"), Console(file=out, width=300))
    assert "CPU: Some CPU [avx2 avx512f]" in out.getvalue().splitlines()[0]


_EXTERNAL = r"""#include <stdio.h>
int main(void) {
  double x[12];
  for (int i = 0; i < 12; i++) x[i] = 0.1 * i;
  printf("final x=%.4f  yaw=%.4f\n", x[0], x[5]);
  printf("ns_per_step %.1f\n", 12.5);
  return 0;
}
"""


def test_the_external_program_is_patched_in_a_copy_to_print_its_final_state_in_full(tmp_path):
    src = tmp_path / "rov6_ref.c"
    src.write_text(_EXTERNAL)
    copy = bench.full_precision_copy(src, tmp_path / "copy")
    assert src.read_text() == _EXTERNAL and copy != src
    text = copy.read_text()
    assert "final x=" not in text and text.count('"final_state"') == 1 and "%.17g" in text
    assert bench.full_precision_copy(copy, tmp_path / "again").read_text() == text  # printed in full already
    other = tmp_path / "other.c"
    other.write_text("int main(void) { return 0; }\n")
    with pytest.raises(ValueError, match="final"):
        bench.full_precision_copy(other, tmp_path / "x")
    if bench.c_compiler() is None:
        pytest.skip("no C compiler")
    run = bench.run_c(bench.compile_c(copy, tmp_path, "ext"), 10)
    assert run.ns_per_step == 12.5 and run.final_state == tuple(0.1 * i for i in range(12))


@pytest.mark.skipif(bench.c_compiler() is None, reason="no C compiler")
def test_the_c_reference_prints_its_final_state_and_its_cost(tmp_path):
    """The packaged C reference builds as C99 without a warning and prints the 12 states and ns_per_step; after
    200 s (its own reference, 2 sin(0.1 t) m, 0.2 sin(0.1 t) rad) it tracks its reference."""
    import math
    import subprocess

    cc = bench.c_compiler()
    exe = tmp_path / "ref"
    out = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-O2", "-o", str(exe),
                          str(bench.C_REFERENCE), "-lm"], capture_output=True, text=True, check=True)
    assert out.stderr == ""
    run = bench.run_c(exe, bench.C_STEPS)
    assert run.final_state is not None and all(math.isfinite(v) for v in run.final_state)
    ref = [2.0 * math.sin(0.1 * 200.0)] * 3 + [0.2 * math.sin(0.1 * 200.0)] * 3
    assert max(abs(a - b) for a, b in zip(run.final_state[:6], ref, strict=True)) < 1e-3
    assert run.ns_per_step > 0.0


def test_lenient_goes_with_check(capsys):
    assert main(["bench", "--lenient"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--lenient" in err and "--check" in err and len(err.splitlines()) == 1


def test_default_jobs_follow_the_cpu_affinity(monkeypatch):
    """run_many, reproduce and tune default to the cores the process may use (a container's or taskset's
    affinity), not the host's count, capped at 8; the bench reports the same figure."""
    import os

    from marinesmc import _pool
    from marinesmc.studies import bench

    monkeypatch.setattr(os, "cpu_count", lambda: 64)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3}, raising=False)
    assert _pool.default_jobs() == 1 and bench.usable_cores() == 1
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(32)), raising=False)
    assert _pool.default_jobs() == 8
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    assert _pool.default_jobs() == 8  # no affinity call: the host's count, capped


def test_the_gymnasium_figure_is_a_lower_bound_and_skipped_where_gymnasium_is_missing():
    slow = dict(GOOD, gym_env_steps_per_s=20000.0)
    assert not _check(slow) and _check(slow, lenient=True)
    assert not _check(dict(GOOD, gym_env_steps_per_s=5000.0), lenient=True)
    missing = {k: v for k, v in GOOD.items() if k != "gym_env_steps_per_s"}
    assert _check(missing) and _check(missing, lenient=True)  # optional: no extra, no figure, no failure


def test_the_plugin_edit_is_checked_and_reproduce_only_where_it_was_timed():
    slow_edit = dict(GOOD, plugin_edit_rerun_s=5.0)
    assert not _check(slow_edit) and _check(slow_edit, lenient=True)
    assert not _check(dict(GOOD, plugin_edit_rerun_s=31.0), lenient=True)
    assert not _check({k: v for k, v in GOOD.items() if k != "plugin_edit_rerun_s"})  # always measured
    for key, strict, gross in (("reproduce_cold_s", 50.0, 401.0), ("reproduce_warm_s", 20.0, 151.0)):
        assert not _check(dict(GOOD, **{key: strict})) and _check(dict(GOOD, **{key: strict}), lenient=True)
        assert not _check(dict(GOOD, **{key: gross}), lenient=True)
    untimed = {k: v for k, v in GOOD.items() if not k.startswith("reproduce_")}  # --no-reproduce
    assert _check(untimed) and _check(untimed, lenient=True)


@pytest.mark.slow
def test_the_plugin_edit_and_the_reproduce_timings_run_what_they_name(tmp_path):
    """The bench's plugin is a valid plugin that each edit changes (the runs' outputs differ), and a reproduce that
    fails is an error, not a figure."""
    import json
    import os

    env = dict(os.environ)
    s = bench.plugin_edit_seconds(env, tmp_path, edits=1)
    assert s > 0.0
    src = (tmp_path / "plugin" / "bench_pd.py").read_text()
    assert "GAIN = 1.1" in src
    m0, m1 = (json.loads((tmp_path / "plugin" / f"out{k}" / "metrics.json").read_text()) for k in (0, 1))
    v0, v1 = ({(r["metric"], r.get("channel")): r["value"] for r in m["records"]} for m in (m0, m1))
    assert v0.keys() == v1.keys() and v0 != v1  # the edited gain moved the vehicle otherwise
    assert bench.reproduce_seconds(env, tmp_path / "r", ["rov6-pid-station"]) > 0.0
    assert (tmp_path / "r" / "metrics.json").is_file()
    with pytest.raises(RuntimeError, match="reproduce failed"):
        bench.reproduce_seconds(env, tmp_path / "bad", ["no-such-study"])
