"""The documentation: the README is a front door of at most 200 lines that links every guide page; no file of
the repository points to a file outside it (but the bench's optional external check, :data:`OUTSIDE_ALLOWED`);
the built site (where CI has built it) renders in a headless browser, its search finds the helix reference, and
every local link of every page resolves."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SITE = DOCS / "_build" / "html"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--virtual-time-budget=15000"]
#: CI builds the site before the tests (.ci/run), so there the site must be present
BUILT = os.environ.get("MARINESMC_DOCS_BUILT") == "1"


def _tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    return [ROOT / p for p in out.stdout.splitlines()]


def test_the_readme_is_a_front_door_linking_every_guide_page():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200
    pages = [p for d in ("guide", "extending", "toolchain") for p in sorted((DOCS / d).glob("*.md"))]
    assert len(pages) >= 10
    missing = [str(p.relative_to(ROOT)) for p in pages if str(p.relative_to(ROOT)) not in readme]
    assert not missing, missing
    for link in re.findall(r"\]\((docs/[^)#\s]+)", readme):
        assert (ROOT / link).exists(), link


#: the one file allowed to name a place outside the repository, and why
OUTSIDE_ALLOWED = {
    "src/marinesmc/studies/bench.py": "the bench's optional check of its C reference against the external program "
                                      "beside a development checkout (skipped where there is none)",
}


def test_no_file_points_outside_the_repository():
    pattern = re.compile(r"(\.\./shared|shared/spec|shared/bench|shared/papers)")
    hits = []
    for p in _tracked():
        if p.suffix in {".png", ".parquet", ".mcap"} or not p.is_file() or p == Path(__file__).resolve():
            continue
        if str(p.relative_to(ROOT)) in OUTSIDE_ALLOWED:
            continue
        try:
            text = p.read_text()
        except UnicodeDecodeError:
            continue
        hits += [f"{p.relative_to(ROOT)}:{i + 1}" for i, line in enumerate(text.splitlines()) if pattern.search(line)]
    assert not hits, hits


def _site() -> Path:
    """The built site, where the build says it is fresh (CI: MARINESMC_DOCS_BUILT=1 after building it); a local
    build left from an earlier checkout may lack pages added since, so without the mark the site's tests skip."""
    if not BUILT:
        pytest.skip("the site's tests run after a build (MARINESMC_DOCS_BUILT=1, as .ci/run sets)")
    if not (SITE / "index.html").is_file():
        pytest.fail("MARINESMC_DOCS_BUILT=1 but docs/_build/html/index.html is missing")
    return SITE


def test_every_local_link_of_the_site_resolves():
    site = _site()
    bad = []
    for page in site.rglob("*.html"):
        if "_modules" in page.parts or "_static" in page.parts:
            continue
        for href in re.findall(r'href="([^"]+)"', page.read_text()):
            u = urlparse(href)
            if u.scheme or href.startswith(("#", "mailto:")):
                continue
            target = (page.parent / unquote(u.path)).resolve()
            if u.path and not target.exists():
                bad.append(f"{page.relative_to(site)} -> {href}")
    assert not bad, bad[:20]


def test_every_page_of_the_guide_is_built():
    site = _site()
    for md in DOCS.rglob("*.md"):
        rel = md.relative_to(DOCS)
        if rel.parts[0] in {"_build", "_ext"}:
            continue
        assert (site / rel.with_suffix(".html")).is_file(), rel


def _dom(url: str, tmp_path: Path) -> str:
    assert CHROMIUM is not None, "chromium must be installed (.ci/run installs it)"
    r = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", url],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"), reason="chromium not installed (CI installs it)")
def test_the_site_renders_and_its_search_finds_the_helix_reference(tmp_path):
    site = _site()
    home = _dom((site / "index.html").as_uri(), tmp_path)
    assert "marinesmc" in home and "Getting started" in home and "Scenario fields" in home
    fields = _dom((site / "reference" / "fields.html").as_uri(), tmp_path)
    assert "reference.radius" in fields and "timing.duration" in fields and "<table" in fields
    found = _dom((site / "search.html").as_uri() + "?q=helix", tmp_path)
    results = re.search(r'<ul[^>]*class="search[^"]*"[^>]*>(.*?)</ul>', found, re.S)
    assert results, found[-3000:]
    assert "reference/fields.html" in results.group(1)
