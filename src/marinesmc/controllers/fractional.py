"""Online fractional calculus: Grünwald–Letnikov derivatives and integrals of any real order.

On a uniform grid t_k = k h the G-L operator of order alpha (alpha > 0: derivative, alpha < 0:
integral, alpha = 0: identity) is

    D^alpha f(t_k) ~= h^-alpha sum_{j=0}^{K} w_j f(t_{k-j}),   w_0 = 1,  w_j = w_{j-1} (1 - (alpha+1)/j),

with K = k (full memory) or K = min(k, L - 1) for a short-memory window of L samples (Podlubny's
short-memory principle). It is first-order accurate in h. alpha = 1 is the backward difference
(f_k - f_{k-1})/h and alpha = -1 the rectangle rule h sum_{i<=k} f_i.

Online use, as in the controllers: the samples go into a preallocated history row (one per
signal), the weights are computed once and stored **reversed** so that the sum at step k is a
forward dot product of two contiguous slices (which LLVM vectorises); nothing is allocated per
step. With full memory the controller blocks the sum: once every B steps :func:`gl_far3` computes
the contribution of all older samples to the next B sums in one cache-tiled pass, and each step
adds only the samples of the current block (:func:`gl_near3`); the result is the same sum.
Units: the result has the units of f times s^-alpha.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def gl_weights(alpha: float, n: int) -> np.ndarray:
    """The first n G-L weights w_j of order alpha (w_j = (-1)^j binom(alpha, j))."""
    w = np.empty(n)
    if n == 0:
        return w
    w[0] = 1.0
    for j in range(1, n):
        w[j] = w[j - 1] * (1.0 - (alpha + 1.0) / j)
    return w


def gl_weights_reversed(alpha: float, n: int) -> np.ndarray:
    """The weights stored reversed: out[n - 1 - j] = w_j (the layout of :func:`gl_sum`)."""
    return np.ascontiguousarray(gl_weights(float(alpha), int(n))[::-1])


@njit(cache=True, fastmath=True, _nrt=False)
def gl_sum(hist: np.ndarray, off: int, k: int, wr: np.ndarray, woff: int, nw: int) -> float:
    """sum_{j=0}^{min(k, nw-1)} w_j hist[off + k - j] with the reversed weights wr[woff:woff+nw].

    ``hist[off:off+k+1]`` holds the samples f_0..f_k; multiply by h^-alpha for D^alpha.
    (Slices with a zero-based loop let LLVM vectorise: about 6x faster than indexed access.)"""
    lo = k - nw + 1
    if lo < 0:
        lo = 0
    base = woff + nw - 1 - k
    a = hist[off + lo:off + k + 1]
    w = wr[base + lo:base + k + 1]
    acc = 0.0
    for i in range(w.shape[0]):
        acc += a[i] * w[i]
    return acc


@njit(cache=True, fastmath=True, _nrt=False)
def gl_sum3(hist: np.ndarray, o0: int, o1: int, o2: int, k: int, wr: np.ndarray, woff: int, nw: int
            ) -> tuple[float, float, float]:
    """:func:`gl_sum` of three histories that share one order (one pass over the weights)."""
    return gl_near3(hist, o0, o1, o2, max(0, k - nw + 1), k, wr, woff, nw)


@njit(cache=True, fastmath=True, _nrt=False)
def gl_far3(hist: np.ndarray, o0: int, o1: int, o2: int, q0: int, wr: np.ndarray, woff: int, nw: int, B: int,
            far: np.ndarray, f0: int, f1: int, f2: int) -> None:
    """Full-memory blocking: far[f + r] = sum_{i < q0} w_{q0 + r - i} hist[o + i] for r = 0..B-1, the part
    of the next B sums that only the history before the block start q0 contributes to.

    Tiled so that a chunk of the three histories and of the weights stays in L1, four outputs at a
    time (each history sample loaded once for 4 x 3 products): compute-bound, where the per-step
    sum is bound by memory traffic. Needs B a multiple of 4 and q0 + B <= nw."""
    for r in range(B):
        far[f0 + r] = 0.0
        far[f1 + r] = 0.0
        far[f2 + r] = 0.0
    CH = 256
    for c0 in range(0, q0, CH):
        c1 = min(q0, c0 + CH)
        m = c1 - c0
        a = hist[o0 + c0:o0 + c1]
        b = hist[o1 + c0:o1 + c1]
        c = hist[o2 + c0:o2 + c1]
        for r in range(0, B, 4):
            base = woff + nw - 1 - q0 - r + c0 - 3
            w = wr[base:base + m + 3]  # output r + j uses w[i + 3 - j]
            x0 = x1 = x2 = x3 = 0.0
            y0 = y1 = y2 = y3 = 0.0
            z0 = z1 = z2 = z3 = 0.0
            for i in range(m):
                ai = a[i]
                bi = b[i]
                ci = c[i]
                w0 = w[i + 3]
                w1 = w[i + 2]
                w2 = w[i + 1]
                w3 = w[i]
                x0 += ai * w0
                x1 += ai * w1
                x2 += ai * w2
                x3 += ai * w3
                y0 += bi * w0
                y1 += bi * w1
                y2 += bi * w2
                y3 += bi * w3
                z0 += ci * w0
                z1 += ci * w1
                z2 += ci * w2
                z3 += ci * w3
            far[f0 + r] += x0
            far[f0 + r + 1] += x1
            far[f0 + r + 2] += x2
            far[f0 + r + 3] += x3
            far[f1 + r] += y0
            far[f1 + r + 1] += y1
            far[f1 + r + 2] += y2
            far[f1 + r + 3] += y3
            far[f2 + r] += z0
            far[f2 + r + 1] += z1
            far[f2 + r + 2] += z2
            far[f2 + r + 3] += z3


@njit(cache=True, fastmath=True, _nrt=False)
def gl_near3(hist: np.ndarray, o0: int, o1: int, o2: int, q0: int, k: int, wr: np.ndarray, woff: int, nw: int
             ) -> tuple[float, float, float]:
    """sum_{i = q0}^{k} w_{k - i} hist[o + i] for three histories (the rest of a blocked sum; with
    q0 = max(0, k - nw + 1) the whole windowed sum)."""
    base = woff + nw - 1 - k
    w = wr[base + q0:base + k + 1]
    a = hist[o0 + q0:o0 + k + 1]
    b = hist[o1 + q0:o1 + k + 1]
    c = hist[o2 + q0:o2 + k + 1]
    x = 0.0
    y = 0.0
    z = 0.0
    for i in range(w.shape[0]):
        wi = w[i]
        x += a[i] * wi
        y += b[i] * wi
        z += c[i] * wi
    return x, y, z


def gl_groups(orders: np.ndarray, nw: int) -> tuple[np.ndarray, np.ndarray]:
    """Group signals by order for :func:`gl_sum3`: rows ``[count, m0, m1, m2, weight_offset]``
    (count <= 3 signals m of one order) and the reversed weights of each distinct order, packed."""
    uniq: list[float] = []
    rows = []
    for a in orders:
        if not any(a == u for u in uniq):
            uniq.append(float(a))
    for g, a in enumerate(uniq):
        members = [m for m, b in enumerate(orders) if b == a]
        for c in range(0, len(members), 3):
            ch = members[c:c + 3]
            rows.append([len(ch), *(ch + [ch[0]] * (3 - len(ch))), g * nw])
    weights = np.concatenate([gl_weights_reversed(a, nw) for a in uniq]) if uniq else np.zeros(0)
    return np.asarray(rows, dtype=float).reshape(-1, 5), weights


@njit(cache=True)
def _gl_series(f: np.ndarray, alpha: float, h: float, nw: int) -> np.ndarray:
    n = f.shape[0]
    wr = gl_weights(alpha, nw)[::-1].copy()
    out = np.empty(n)
    scale = h ** (-alpha)
    for k in range(n):
        out[k] = scale * gl_sum(f, 0, k, wr, 0, nw)
    return out


def gl_series(f: np.ndarray, alpha: float, h: float, memory: float | None = None) -> np.ndarray:
    """D^alpha of the samples f (at t_k = k h, k = 0..) at every sample, computed online.

    ``memory``: short-memory window in seconds (None: full history)."""
    f = np.ascontiguousarray(f, dtype=float)
    if not h > 0 or not math.isfinite(h):
        raise ValueError(f"h must be a positive time step, got {h!r}")
    nw = f.shape[0] if memory is None else max(1, min(f.shape[0], int(round(memory / h)) + 1))
    return _gl_series(f, float(alpha), float(h), nw)


def memory_samples(memory: float | None, h: float, n_samples: int) -> int:
    """Number of history samples L a window of ``memory`` seconds keeps (full: n_samples)."""
    if memory is None or math.isinf(memory):
        return n_samples
    return max(1, min(n_samples, int(round(memory / h)) + 1))
