"""The machine a figure was measured on, as the speed figures and the benchmark name it."""

from __future__ import annotations

import platform
import re
from pathlib import Path

#: the vector extensions that decide how fast compiled numeric code runs, besides every ``avx512*`` subset
#: (x86: avx, avx2, fma; Arm: asimd, sve, sve2)
VECTOR_FLAGS = ("avx", "avx2", "fma", "asimd", "sve", "sve2")


def _cpuinfo() -> str | None:
    """/proc/cpuinfo's text, None where there is none (not Linux)."""
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return None


def _field(info: str, names: str) -> str | None:
    """The value of the first /proc/cpuinfo line named by the regex ``names`` (stripped), None where there is none."""
    m = re.search(rf"^(?:{names})\s*:\s*(.*)$", info, re.M)
    return m.group(1).strip() if m else None


def cpu_name() -> str:
    """/proc/cpuinfo's model name and whether the CPU has AVX2 / AVX-512 (the ratio to C moves between CPUs)."""
    info = _cpuinfo()
    if info is None:
        return platform.processor() or platform.machine()
    model = _field(info, "model name")
    flags = set((_field(info, "flags") or "").split())
    simd = "AVX-512" if any(f.startswith("avx512") for f in flags) else ("AVX2" if "avx2" in flags else "no AVX2")
    return f"{model if model is not None else 'unknown'} ({simd})"


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo's ``model name``; the platform's processor or machine name where
    /proc/cpuinfo has none, as on Arm or off Linux)."""
    info = _cpuinfo()
    model = _field(info, "model name") if info else None
    return model or platform.processor() or platform.machine() or "unknown"


def cpu_vector_flags() -> tuple[str, ...]:
    """The CPU's vector-extension flags, as /proc/cpuinfo spells them and in its order: those of
    :data:`VECTOR_FLAGS` and every AVX-512 subset (``avx512f``, ``avx512dq``, ``avx512bw``, ``avx512vl``, ...);
    empty where /proc/cpuinfo lists none or is absent."""
    info = _cpuinfo()
    flags = (_field(info, "flags|Features") or "").split() if info else []
    return tuple(dict.fromkeys(f for f in flags if f in VECTOR_FLAGS or f.startswith("avx512")))


def cpu_description() -> str:
    """The CPU as every speed figure names it: its model and its vector flags, e.g. ``AMD EPYC [avx avx2 fma
    avx512f avx512dq avx512bw avx512vl]`` (``[no vector flags known]`` where none are listed)."""
    flags = cpu_vector_flags()
    return f"{cpu_model()} [{' '.join(flags) if flags else 'no vector flags known'}]"
