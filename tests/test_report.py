"""The reproduction report: rendered in a real headless browser (Debian's chromium)."""

import json
import os
import re
import shutil
import subprocess

import pytest

from marinesmc.cli import main
from marinesmc.report import PAPERS, claims_json

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
_FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
          "--hide-scrollbars", "--virtual-time-budget=10000"]


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    mc = out.parent / "mc-report-test.toml"  # a small Monte Carlo study file, for its report section
    mc.write_text('''name = "mc-report-test"
[base]
vehicle = { model = "cybership2" }
timing = { duration = 2.0, plant_rate_hz = 100, control_rate_hz = 100 }
reference = { kind = "constant", value = { x = 1.0 } }
controller = { kind = "pid", kp = { x = 40 }, kd = { x = 60 } }
[[variants]]
name = "soft"
[[variants]]
name = "stiff"
set = { "controller.kp.x" = 80.0 }
[monte_carlo]
runs = 3
vary = { "vehicle.mismatch.scale" = { uniform = [0.8, 1.2] } }
''')
    assert main(["reproduce", "zhou2024-case1", "tugal2022-circle", "tan2025-s1", str(mc), "--jobs", "1", "--out",
                 str(out)]) == 0
    return out


def test_page_has_every_section_and_the_claims_table(report_dir):
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    for paper in PAPERS:
        assert f'<section id="{paper}"' in page
    assert '<table id="claims">' in page
    assert "http://" not in page and "https://" not in page  # offline: nothing from outside
    # claims of the papers not run are marked so, the others are decided
    recs = json.loads((report_dir / "metrics.json").read_text())["records"]
    cl = claims_json(recs)
    assert {c["paper"] for c in cl} == set(PAPERS)
    decided = {c["claim"]: c["holds"] for c in cl if c["holds"] is not None}
    assert decided["S1: AFONFTSMC tracks with lower position error than NTSMC"] is True
    assert decided["Exp. 1 (circle, progressive wave): SMC-TDE tracks better than PID"] is True
    assert all(c["holds"] is None for c in cl if c["paper"] == "liu2019")
    assert page.count('class="notrun"') >= 3


def test_report_rebuilds_from_saved_results(report_dir):
    page = report_dir / "index.html"
    before = page.read_text(encoding="utf-8")
    page.unlink()
    assert main(["report", str(report_dir)]) == 0
    assert page.read_text(encoding="utf-8") == before


def test_report_of_a_directory_without_results_is_a_clean_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "DIR" in err and "metrics.json" in err and "Traceback" not in err


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"), reason="chromium not installed (CI installs it)")
def test_headless_browser_renders_everything(report_dir):
    """No script errors, every image loaded (naturalWidth > 0), sections and claims table in the
    rendered DOM; a full-page screenshot is saved next to the report."""
    assert CHROMIUM is not None, "chromium must be installed by .ci/run"
    url = (report_dir / "index.html").resolve().as_uri()
    dom = subprocess.run([CHROMIUM, *_FLAGS, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    body = re.search(r"<body([^>]*)>", dom.stdout).group(1)
    attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body))
    assert attrs.get("ready") == "1", body
    assert attrs["errors"] == "0"
    assert attrs["bad-images"] == "", attrs["bad-images"]
    n_png = len(list((report_dir / "figures").glob("*.png")))
    assert int(attrs["images"]) == n_png > 5
    for paper in PAPERS:
        assert f'id="{paper}"' in dom.stdout
    assert 'id="claims"' in dom.stdout
    assert 'id="montecarlo"' in dom.stdout and "soft &lt; stiff" in dom.stdout
    assert "Uncaught" not in dom.stderr
    shot = report_dir / "screenshot.png"
    subprocess.run([CHROMIUM, *_FLAGS, "--window-size=1280,6000", f"--screenshot={shot}", url],
                   capture_output=True, text=True, timeout=120, check=True)
    assert shot.stat().st_size > 50_000


def _rec(sc, ctrl, metric, channel, value):
    return {"scenario": sc, "controller": ctrl, "metric": metric, "channel": channel, "value": value, "unit": "",
            "paper_value": None}


def test_comparison_beyond_the_papers_is_computed_from_the_records():
    from marinesmc.report import _comparison_parts, _comparison_rows

    st = "super-twisting-zhou2024-case2"
    recs = []
    for var, lab, en, ss, ch, eff in (("a", "A", 2.0, 0.1, (1.0, 2.0), 5.0), ("b", "B", 1.0, 0.3, (4.0, 0.5), 7.0)):
        sc = f"{st}.{var}"
        recs += [_rec(sc, lab, "error_norm", "all", en), _rec(sc, lab, "ss_position_rmse", "xy", ss),
                 _rec(sc, lab, "chattering", "x", ch[0]), _rec(sc, lab, "chattering", "y", ch[1]),
                 _rec(sc, lab, "control_effort", "all", eff)]
    recs.append(_rec("other.c", "C", "error_norm", "all", 0.01))  # not in the study: never a row
    rows = _comparison_rows(recs, st)
    assert rows == [("A", [2.0, 0.1, 3.0, 5.0]), ("B", [1.0, 0.3, 4.5, 7.0])]
    summary, section = _comparison_parts(recs)
    assert len(summary) == 1
    assert "error norm: lowest B" in summary[0] and "steady-state xy RMSE (m): lowest A" in summary[0]
    assert "chattering, sum over DOFs: lowest A" in summary[0] and "effort: lowest A" in summary[0]
    # a missing channel value makes the sum missing, never a partial sum
    recs[2]["value"] = None
    assert _comparison_rows(recs, st)[0][1][2] is None
    assert _comparison_parts([r for r in recs if not r["scenario"].startswith(st)]) == ([], [])
