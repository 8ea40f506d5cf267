"""Cheaper calls into compiled functions that take function pointers (numba first-class functions).

The loop takes the control update and the vehicle structure's kernels as function pointers
(:mod:`marinesmc.sim.loop`). Every call from Python converts each of those dispatchers to its addresses
through ``numba.experimental.function_type._get_wrapper_address`` and ``_get_jit_address``, which look the
compiled symbol up in LLVM each time: about 75 us per pointer, so 0.4 ms per call of the loop, which a
fleet paid at every state exchange. The addresses of a compiled overload never change in a process, so
:func:`install` memoises both lookups per (dispatcher, signature). Where numba lays this out differently,
nothing is changed and calls only stay slower.
"""

from __future__ import annotations

from typing import Any

_MEMO: dict[tuple[str, int, Any], tuple[Any, int]] = {}
_INSTALLED = False


#: by the identities of the dispatcher and the signature object: hashing a long signature costs ~35 us
_BY_ID: dict[tuple[str, int, int], tuple[Any, Any, int]] = {}


def _memoised(kind: str, fn: Any) -> Any:
    def lookup(func: Any, sig: Any) -> int:
        fast = _BY_ID.get((kind, id(func), id(sig)))
        if fast is not None and fast[0] is func and fast[1] is sig:
            return fast[2]
        key = (kind, id(func), sig)
        hit = _MEMO.get(key)
        if hit is None or hit[0] is not func:
            addr = fn(func, sig)
            if addr > 0:  # -1: no implementation (an unused argument); not worth keeping
                _MEMO[key] = (func, addr)  # the object is kept alive, so its id is not reused
            return addr
        if len(_BY_ID) < 4096:  # both objects kept alive in the entry, so their ids are not reused
            _BY_ID[(kind, id(func), id(sig))] = (func, sig, hit[1])
        return hit[1]

    lookup.__wrapped__ = fn  # type: ignore[attr-defined]
    return lookup


def install() -> None:
    """Memoise numba's address lookups for first-class function arguments (once per process)."""
    global _INSTALLED
    if _INSTALLED:
        return
    _INSTALLED = True
    try:
        from numba.experimental import function_type as ft
    except ImportError:  # pragma: no cover - another numba layout
        return
    for name, kind in (("_get_wrapper_address", "w"), ("_get_jit_address", "j")):
        fn = getattr(ft, name, None)
        if callable(fn) and not hasattr(fn, "__wrapped__"):
            setattr(ft, name, _memoised(kind, fn))
