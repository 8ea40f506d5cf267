"""Numba cache location keyed by the package sources.

numba's ``cache=True`` invalidates a cached function only when *its own* file changes, not when
a kernel it calls changes, so a stale closed loop could be loaded after an edit or upgrade.
Before any kernel is decorated we point numba at ``<base>/<hash of every .py in the package>``,
where ``<base>`` is ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/marinesmc`` (default
``~/.cache/marinesmc``). Any change to any source file therefore gets a fresh cache.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def configure() -> str:
    import numba

    pkg = Path(__file__).resolve().parent
    h = hashlib.sha256(numba.__version__.encode())
    for p in sorted(pkg.rglob("*.py")):
        h.update(p.relative_to(pkg).as_posix().encode())
        h.update(p.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "marinesmc"
    )
    path = os.path.join(base, h.hexdigest()[:16])
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:  # read-only home: fall back to numba's default (next to the sources)
        return str(numba.config.CACHE_DIR)
    numba.config.CACHE_DIR = path
    return path


CACHE_DIR = configure()
