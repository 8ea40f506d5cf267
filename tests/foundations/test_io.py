"""marinesmc._io: atomic writes and what a killed writer leaves behind."""

import os
import subprocess
import sys

from marinesmc._io import atomic_path, remove_stale_temporaries


def test_only_the_temporaries_of_dead_processes_are_removed(tmp_path):
    """atomic_path's temporary of a process that has ended goes; a running process's, a file of another name
    pattern and a finished output stay."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True)
    gone = int(dead.stdout)
    with atomic_path(tmp_path / "live.json") as tmp:  # this process's own, still being written
        tmp.write_text("{}")
        names = [f".run.{gone}.tmp.json", f".a.b.{gone}.tmp.json", f".bare.{gone}.tmp", ".nopid.tmp.json", "x.json"]
        for n in names:
            (tmp_path / n).write_text("x")
        remove_stale_temporaries(tmp_path)
        left = sorted(p.name for p in tmp_path.iterdir())
        assert left == sorted([tmp.name, ".nopid.tmp.json", "x.json"])
        assert tmp.name == f".live.{os.getpid()}.tmp.json"
    assert (tmp_path / "live.json").read_text() == "{}"
