r"""Vectorisable ``sincos``, ``atan2`` and angle wrapping for the SIMD batch kernel.

Why a second trigonometry: numba calls libm for ``math.sin``/``math.cos``/``math.atan2``,
and pip's llvmlite has no vector math library (SVML), so a loop over trajectories that calls
them cannot be vectorised. These functions are straight-line float arithmetic (no calls, no
integer logic, no branches: the quadrant is chosen by arithmetic on floats and by selects),
so LLVM can compile a loop over lanes that uses them into packed AVX instructions. They are
``inline="always"`` so that numba pastes them into the caller's loop body. The exact kernels
(:mod:`acrobot.kernels`) keep libm; only ``simulate_many(..., precision="fast")``
uses these.

Accuracy (``tests/test_simd_fastmath.py`` measures it on 10⁷ arguments against the x87
long-double ``sinl``/``cosl``/``atan2l`` that ``numpy.longdouble`` calls, i.e. against the
true value to ~2⁻¹¹ ulp):

- :func:`sincos`: ≤ 2 ulp for ``|x| ≤ 2²⁰ π/2`` (~1.6e6 rad; measured ≈ 1.5 ulp), the
  range the batch state reaches (rates are bounded by ``RUNAWAY_RATE`` = 1e5 rad/s, runs
  are seconds to minutes long, so ``|θ| ≲`` 1e6 in the worst case and below 1e4 in practice).
  Cody-Waite reduction by π/2 with the three-part constant of Cephes (the first two parts
  have 27 and 22 significant bits, so ``x - k DP1`` and the next difference are exact for
  ``|k| < 2²⁶``; each step is an explicit fused multiply-add, :func:`fma`, so a single
  rounding) plus a fourth part: the three parts sum to π/2 only to 8.5e-32, which
  for ``x`` within 1e-13 of ``k π/2`` (``k`` ~ 1e4) alone is an error of tens of ulp of the
  small result; then the Cephes ``sin.c`` polynomials on [-π/4, π/4] (degree 13 for sin, 14
  for cos).
- :func:`atan2`: ≤ 2 ulp (measured ≈ 1 ulp) over all finite ``(y, x) ≠ (0, 0)``: Cephes
  ``atan.c`` (reduction to ``|t| ≤ 0.66`` by ``t = (a - b)/(a + b)`` or ``-b/a``, a
  rational (4, 5) approximation, the low part of π/2 and π/4 added back), the quadrant
  by selects. ``atan2(0, 0)`` is NaN here (libm gives 0); the CoM of the Acrobot is never at
  the base for the plants of this project (``mp lcp + ma lp > ma lca``).
- :func:`wrap`: the angle wrapped to (-π, π] by Cody-Waite with 2π in four parts: within
  1 ulp of the exact remainder (the scalar kernels' ``π - (π - a) mod 2π`` rounds ``π - a``
  first, so it is the less accurate of the two; they differ only at ``|a|`` within ulps of
  an odd multiple of π, where the two choices ±π are the same angle). A result at ``-π``
  is turned into ``π`` as the scalar kernels do: the torus grids start at ``θ = -π``
  exactly, and the laws that use the wrapped angle linearly (LQR, the PD terms of the
  swing-ups) would otherwise start those rows with the opposite torque.

Rounding to an integer is done in float by the ``1.5 · 2⁵²`` trick (``(x + RND) - RND``),
which needs IEEE addition (no ``reassoc`` fast-math flag; the kernel uses none,
:data:`FASTMATH`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["FASTMATH", "fma", "sincos", "atan2", "wrap"]

#: Fast-math flags of the SIMD kernel: none. Every flag that lets LLVM change a result
#: (``contract``: fuse ``a * b + c``; ``arcp``: ``a / b`` as ``a * (1 / b)``) leaves the
#: choice to the optimiser, and numba optimises the same code twice in different contexts:
#: the parallel loop's gufunc as its own library (what runs in the process that compiled it)
#: and again linked into its caller's module (the copy written to the cache and run by every
#: later process). The two copies fused different pairs, and the fast kernel's results
#: depended on whether it had been compiled or loaded (6.7e-7 on ComSip's 5 s torus runs).
#: Without flags every optimisation preserves IEEE results, so both copies agree bit for
#: bit (``tests/test_fast_determinism.py``); the fused multiply-adds the trigonometry needs
#: are written out (:func:`fma`), which is exact and the same in every copy. Also no
#: ``reassoc`` (the rounding trick) and no ``nnan``/``ninf`` (divergence is detected by NaN/inf).
FASTMATH: frozenset[str] = frozenset()


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``: the FMA instruction, packed in
    a vectorised loop), for float64 ``a, b, c``."""
    if not all(isinstance(v, types.Float) for v in (a, b, c)):
        return None
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        a, b, c = (
            context.cast(builder, v, t, types.float64)
            for v, t in zip(args, signature.args, strict=True)
        )
        return builder.fma(a, b, c)

    return sig, codegen


def vjit(func):
    """Compile a lane function: inlined into the caller's loop (``inline="always"``)."""
    return njit(
        inline="always", cache=True, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False
    )(func)


RND = 6755399441055744.0  # 1.5 * 2**52: (x + RND) - RND is x rounded to the nearest integer
TWO_OVER_PI = 0.63661977236758134308  # 2/π
# π/2 = DP1 + DP2 + DP3 (Cephes sin.c's π/4 parts, doubled: exact scaling by 2)
DP1 = 1.57079625129699707031e00
DP2 = 7.54978941586159635335e-08
DP3 = 5.39030285815811905290e-15
DP4 = 8.4784276603689e-32  # π/2 - (DP1 + DP2 + DP3): needed within ~1e-13 of a multiple of π/2
INV_TWO_PI = 0.15915494309189533577  # 1/(2π)
# Cephes sin.c: sin r = r + r z S(z), cos r = 1 - z/2 + z² C(z), z = r², |r| ≤ π/4
S0 = 1.58962301576546568060e-10
S1 = -2.50507477628578072866e-8
S2 = 2.75573136213857245213e-6
S3 = -1.98412698295895385996e-4
S4 = 8.33333333332211858878e-3
S5 = -1.66666666666666307295e-1
C0 = -1.13585365213876817300e-11
C1 = 2.08757008419747316778e-9
C2 = -2.75573141792967388112e-7
C3 = 2.48015872888517045348e-5
C4 = -1.38888888888730564116e-3
C5 = 4.16666666666665929218e-2
# Cephes atan.c: atan t = t + t z P(z)/Q(z), z = t², |t| ≤ 0.66
P0 = -8.750608600031904122785e-1
P1 = -1.615753718733365076637e1
P2 = -7.500855792314704667340e1
P3 = -1.228866684490136173410e2
P4 = -6.485021904942025371773e1
Q0 = 2.485846490142306297962e1
Q1 = 1.650270098316988542046e2
Q2 = 4.328810604912902668951e2
Q3 = 4.853903996359136964868e2
Q4 = 1.945506571482613964425e2
T3P8 = 2.41421356237309504880  # tan(3π/8)
MOREBITS = 6.123233995736765886130e-17  # π/2 - fl(π/2)
PIO2 = 1.57079632679489661923
PIO4 = 0.78539816339744830962
PI = 3.14159265358979323846
PI_LO = 1.2246467991473532e-16  # π - fl(π)


@vjit
def sincos(x):
    """``(sin x, cos x)`` of a float ``x`` [rad]; ≤ 2 ulp for ``|x| ≤ 2²⁰ π/2`` (module
    docstring). NaN and ±inf give NaN."""
    k = (x * TWO_OVER_PI + RND) - RND  # nearest integer to x / (π/2), in float
    r = fma(-k, DP4, fma(-k, DP3, fma(-k, DP2, fma(-k, DP1, x))))  # Cody-Waite: x - k π/2
    z = r * r
    ps = fma(fma(fma(fma(fma(S0, z, S1), z, S2), z, S3), z, S4), z, S5)
    pc = fma(fma(fma(fma(fma(C0, z, C1), z, C2), z, C3), z, C4), z, C5)
    s = fma(r * z, ps, r)
    c = fma(z * z, pc, fma(-0.5, z, 1.0))
    # quadrant q = k mod 4 without integers: h = frac(k/2) is 0 or 1/2 (k odd), f = frac(k/4)
    h = k * 0.5 - np.floor(k * 0.5)
    f = k * 0.25 - np.floor(k * 0.25)
    odd = h > 0.25  # q = 1, 3: sin x = ±cos r, cos x = ∓sin r
    sn = c if odd else s
    cs = s if odd else c
    sn = -sn if f > 0.375 else sn  # q = 2, 3: sin x < 0 branch of the circle
    cs = -cs if (f > 0.125 and f < 0.625) else cs  # q = 1, 2
    return sn, cs


@vjit
def atan2(y, x):
    """``atan2(y, x)`` [rad] in (-π, π]; ≤ 2 ulp (module docstring). NaN for (0, 0)."""
    a = abs(y)
    b = abs(x)
    big = a > T3P8 * b  # |y/x| > tan(3π/8): atan = π/2 - atan(b/a)
    mid = a > 0.66 * b  # 0.66 < |y/x| ≤ tan(3π/8): atan = π/4 + atan((a-b)/(a+b))
    num = -b if big else (a - b if mid else a)
    den = a if big else (a + b if mid else b)
    base = PIO2 if big else (PIO4 if mid else 0.0)
    more = MOREBITS if big else (0.5 * MOREBITS if mid else 0.0)
    t = num / den
    z = t * t
    pz = fma(fma(fma(fma(P0, z, P1), z, P2), z, P3), z, P4)
    qz = fma(fma(fma(fma(z + Q0, z, Q1), z, Q2), z, Q3), z, Q4)
    r = base + (fma(t, z * pz / qz, t) + more)  # atan(a / b) in [0, π/2]
    r = (PI - r) + PI_LO if x < 0.0 else r  # left half-plane
    return -r if y < 0.0 else r


@vjit
def wrap(a):
    """Angle ``a`` [rad] wrapped to (-π, π] (module docstring)."""
    k = (a * INV_TWO_PI + RND) - RND  # nearest integer to a / 2π (ties to even: -π stays)
    r = fma(-k, 4.0 * DP4, fma(-k, 4.0 * DP3, fma(-k, 4.0 * DP2, fma(-k, 4.0 * DP1, a))))
    return -r if r <= -PI else r  # the scalar kernels' half-open (-π, π]: -π is π
