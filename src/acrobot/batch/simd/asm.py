"""The vectorisation check: the assembly of :func:`~acrobot.batch.simd.block_kernel` and a
census of its floating-point instructions (``tests/test_simd.py``, ``bench/bench_simd.py``)."""

from __future__ import annotations

from numba import njit

from .._fastmath import FASTMATH
from .block import block_kernel


def block_asm() -> str:
    """Assembly of :func:`block_kernel` (float64 arrays, int64 kind/n/rec_every), compiled
    afresh without the cache (numba does not keep the assembly of cached code)."""
    twin = njit(cache=False, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False)(
        block_kernel.py_func
    )
    f2 = "float64[:, ::1]"
    f3 = "float64[:, :, ::1]"
    sig = (
        f"void(float64[::1], int64, float64[::1], float64, int64, float64[::1], {f2}, int64,"
        f" int64, int64, float64, float64, float64, float64, int64, {f3}, {f2}, {f2}, float64[::1])"
    )
    twin.compile(sig)
    return twin.inspect_asm(twin.signatures[0])


def asm_census(asm: str) -> dict[str, int]:
    """Count floating-point instructions in ``asm`` by kind: ``packed_zmm``, ``packed_ymm``,
    ``packed_xmm`` (``v...pd`` on 512-, 256-, 128-bit registers), ``scalar`` (``v...sd``),
    ``fma_zmm``/``fma_ymm`` (packed fused multiply-adds) and ``calls``."""
    import re

    pd = re.findall(r"^\s+(v\w+pd)\s+([^\n]*)$", asm, flags=re.M)
    return {
        "packed_zmm": sum("%zmm" in ops for _, ops in pd),
        "packed_ymm": sum("%ymm" in ops and "%zmm" not in ops for _, ops in pd),
        "packed_xmm": sum("%xmm" in ops and "mm" not in ops.replace("%xmm", "") for _, ops in pd),
        "fma_zmm": sum(op.startswith("vf") and "%zmm" in ops for op, ops in pd),
        "fma_ymm": sum(op.startswith("vf") and "%ymm" in ops for op, ops in pd),
        "scalar": len(re.findall(r"^\s+v\w+sd\s", asm, flags=re.M)),
        "calls": len(re.findall(r"^\s+call", asm, flags=re.M)),
    }
