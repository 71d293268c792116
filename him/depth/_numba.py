"""Compiling the depth kernels with numba: on-disk cache, a fallback without it, and fused multiply-add.

numba is imported only here, by :func:`compile_kernels`, when a compiled path is first asked for; without
numba every caller keeps its numpy path. The kernels are single-threaded and ``nogil``; their machine
code is cached on disk (``cache=True``: numba's usual cache directories or ``NUMBA_CACHE_DIR``), and
where no cache directory is writable they are compiled in every process.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from types import SimpleNamespace

import numpy as np

__all__ = ["LANES", "add_lanes", "compile_kernels", "fma32", "fma64", "numba_available"]

LANES = 16
"""Width of :func:`add_lanes`: int64 lanes added or subtracted together (four AVX2 vectors)."""

log = logging.getLogger(__name__)


def numba_available() -> bool:
    """Whether numba imports."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def fma32(a: float, b: float, c: float) -> float:
    """``a·b + c`` with one rounding, in float32 (the plain Python body is a stand-in for the numba one)."""
    return float(np.float32(np.float64(a) * np.float64(b) + np.float64(c)))


def fma64(a: float, b: float, c: float) -> float:
    """``a·b + c`` with one rounding, in float64 (the Python stand-in is exact only for small integers)."""
    return a * b + c


def add_lanes(acc: np.ndarray, table: np.ndarray, offset: int, negate: bool) -> None:
    """``acc[:LANES] ±= table[offset : offset + LANES]`` for int64 arrays (the compiled body is four
    <4 x i64> vector operations)."""
    if negate:
        acc[:LANES] -= table[offset : offset + LANES]
    else:
        acc[:LANES] += table[offset : offset + LANES]


def _add_lanes_intrinsic() -> object:
    """:func:`add_lanes` as LLVM vector loads, adds and stores (numba does not vectorise such short
    loops: it cannot tell that the two arrays do not overlap)."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _add_lanes(typingctx, acc, table, offset, negate):
        sig = types.void(acc, table, offset, negate)

        def codegen(context, builder, signature, args):
            a = context.make_array(signature.args[0])(context, builder, args[0])
            t = context.make_array(signature.args[1])(context, builder, args[1])
            vty = ir.VectorType(ir.IntType(64), 4)
            pa = builder.bitcast(a.data, vty.as_pointer())
            pt = builder.bitcast(builder.gep(t.data, [args[2]]), vty.as_pointer())
            for i in range(LANES // 4):
                qa = builder.gep(pa, [ir.Constant(ir.IntType(64), i)])
                qt = builder.gep(pt, [ir.Constant(ir.IntType(64), i)])
                va, vt = builder.load(qa, align=8), builder.load(qt, align=8)
                builder.store(builder.select(args[3], builder.sub(va, vt), builder.add(va, vt)), qa, align=8)
            return context.get_dummy_value()

        return sig, codegen

    return _add_lanes


def _fma_intrinsic(bits: int) -> object:
    """``fma32`` / ``fma64`` as an LLVM ``llvm.fma`` call, which compiles to one fused multiply-add."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    nb_type = types.float32 if bits == 32 else types.float64

    @intrinsic
    def _fma(typingctx, a, b, c):
        sig = nb_type(nb_type, nb_type, nb_type)

        def codegen(context, builder, signature, args):
            t = args[0].type
            fn = builder.module.declare_intrinsic("llvm.fma", [t], ir.FunctionType(t, [t, t, t]))
            return builder.call(fn, args)

        return sig, codegen

    return _fma


def compile_kernels(functions: Iterable[Callable[..., object]], **options: object) -> SimpleNamespace | None:
    """The ``functions`` as ``numba.njit(cache=True, nogil=True, **options)`` dispatchers, by name.

    Returns None when numba is missing. Each dispatcher replaces its function in the function's module,
    so that kernels calling one another call the compiled code, and the module globals ``fma32``, ``fma64``
    and ``add_lanes`` used by a kernel are bound to their intrinsics (numba caches no recursive kernel
    reliably: write none). Compilation happens on the
    first call of each kernel (or loads from the disk cache).
    """
    try:
        import numba
    except ImportError:
        return None
    fns = [getattr(fn, "py_func", fn) for fn in functions]  # a second call finds dispatchers
    factories = {
        "fma32": lambda: _fma_intrinsic(32),
        "fma64": lambda: _fma_intrinsic(64),
        "add_lanes": _add_lanes_intrinsic,
    }
    for name, factory in factories.items():
        if any(name in fn.__code__.co_names for fn in fns):
            compiled = factory()
            for fn in fns:
                if name in fn.__code__.co_names:
                    fn.__globals__[name] = compiled
    out = {}
    for fn in fns:
        try:
            out[fn.__name__] = numba.njit(cache=True, nogil=True, **options)(fn)
        except RuntimeError as exc:  # no writable cache directory: compile in every process
            log.debug("numba cache unavailable (%s); compiling %s without it", exc, fn.__name__)
            out[fn.__name__] = numba.njit(cache=False, nogil=True, **options)(fn)
    for fn in fns:
        fn.__globals__[fn.__name__] = out[fn.__name__]
    return SimpleNamespace(**out)
