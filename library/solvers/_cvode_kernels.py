"""The numba C callbacks of :mod:`aeroelastic.solvers.cvode_compiled`, compiled
once and cached on disk (imported only when the compiled path is used).

Each reads its mode from ``user_data``, a float64 buffer laid out by
:func:`~aeroelastic.solvers.cvode_compiled.mode_buffer` (int64 header slots:
n, m, the rows held dense, the nonzeros of the compressed rows, and the byte
offset of the data pointer in the serial N_Vector's and the dense
SUNMatrix's content, which :func:`~aeroelastic.solvers.cvode_compiled.library`
verified against SUNDIALS' own accessors). The states are read through that
offset rather than by calling the accessors, so that no callback refers to a
library address and the compiled code can be cached.
"""

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

HEADER = 8  # int64 slots before a mode buffer's arrays
MESSAGE = 512  # bytes kept of SUNDIALS' last error message

f64, i32, vp = types.float64, types.int32, types.voidptr
#: Reassociation lets LLVM vectorize the dot products; no nnan/ninf, which would drop the finiteness test.
FAST = {"reassoc", "contract"}


@intrinsic
def _pointer_at(typingctx, base, offset):
    """The pointer stored ``offset`` bytes into the struct at ``base``."""
    def codegen(context, builder, signature, args):
        address = builder.gep(args[0], [args[1]])
        return builder.load(builder.bitcast(address, ir.PointerType(ir.PointerType(ir.IntType(8)))))

    return types.voidptr(types.voidptr, types.int64), codegen


@numba.njit(cache=True)
def _data(handle, offset):
    """The data pointer of a serial N_Vector or a dense SUNMatrix (content first in the struct)."""
    return _pointer_at(_pointer_at(handle, 0), offset)


@numba.njit(cache=True)
def _unpack(ud):
    head = numba.carray(ud, (HEADER,), dtype=np.int64)
    n, m, nd, nnz = head[0], head[1], head[2], head[3]
    size = HEADER + nd + nd * n + (n + 1) + 2 * nnz + n + m * n + 2 * m
    return n, m, nd, nnz, head[4], numba.carray(ud, (size,), dtype=np.float64), numba.carray(ud, (size,),
                                                                                              dtype=np.int64)


@numba.njit(fastmath=FAST, cache=True)
def _matvec(n, nd, nnz, buf, ints, x, y):
    """y = A x: the compressed rows, then the dense ones; the offset after A's arrays."""
    ip = HEADER + nd + nd * n
    ix = ip + n + 1
    dv = ix + nnz
    for i in range(n):
        s = 0.0
        for k in range(ints[ip + i], ints[ip + i + 1]):
            s += buf[dv + k] * x[ints[ix + k]]
        y[i] = s
    o = HEADER + nd
    for k in range(nd):
        s = 0.0
        for j in range(n):
            s += buf[o + k * n + j] * x[j]
        y[ints[HEADER + k]] = s
    return dv + nnz


@numba.cfunc(i32(f64, vp, vp, vp), fastmath=FAST, cache=True)
def rhs(t, yv, ypv, ud):
    n, m, nd, nnz, off, buf, ints = _unpack(ud)
    y = numba.carray(_data(yv, off), (n,), dtype=np.float64)
    yp = numba.carray(_data(ypv, off), (n,), dtype=np.float64)
    oc = _matvec(n, nd, nnz, buf, ints, y, yp)
    total = 0.0
    for i in range(n):
        yp[i] += buf[oc + i]
        total += yp[i]
    return 0 if np.isfinite(total) else 1  # recoverable: CVODE retries with a shorter step, then fails


@numba.cfunc(i32(f64, vp, types.CPointer(f64), vp), fastmath=FAST, cache=True)
def roots(t, yv, gout, ud):
    n, m, nd, nnz, off, buf, ints = _unpack(ud)
    y, g = numba.carray(_data(yv, off), (n,), dtype=np.float64), numba.carray(gout, (m,))
    oG = HEADER + nd + nd * n + (n + 1) + 2 * nnz + n
    og = oG + m * n
    for k in range(m):
        s = 0.0
        for j in range(n):
            s += buf[oG + k * n + j] * y[j]
        g[k] = s + buf[og + k] + buf[og + m + k]  # G y + g0 + shift
    return 0


@numba.cfunc(i32(vp, vp, f64, vp, vp, vp, vp), fastmath=FAST, cache=True)
def jtimes(vv, jvv, t, yv, fyv, ud, tmp):
    n, m, nd, nnz, off, buf, ints = _unpack(ud)
    _matvec(n, nd, nnz, buf, ints, numba.carray(_data(vv, off), (n,), dtype=np.float64),
            numba.carray(_data(jvv, off), (n,), dtype=np.float64))
    return 0


@numba.cfunc(i32(f64, vp, vp, vp, vp, vp, vp, vp), cache=True)
def jac(t, yv, fyv, J, ud, tmp1, tmp2, tmp3):
    n, m, nd, nnz, off, buf, ints = _unpack(ud)
    JJ = numba.carray(_data(J, off), (n, n), dtype=np.float64)  # column-major: JJ[j, i] is A[i, j]
    JJ[:, :] = 0.0
    ip = HEADER + nd + nd * n
    ix = ip + n + 1
    dv = ix + nnz
    for i in range(n):
        for k in range(ints[ip + i], ints[ip + i + 1]):
            JJ[ints[ix + k], i] = buf[dv + k]
    o = HEADER + nd
    for k in range(nd):
        i = ints[HEADER + k]
        for j in range(n):
            JJ[j, i] = buf[o + k * n + j]
    return 0


@numba.cfunc(types.void(i32, vp, vp, vp, i32, vp, vp), cache=True)
def errors(line, func, file, msg, code, ud, ctx):
    """Keeps SUNDIALS' last message (for the SolverError) instead of printing it."""
    out = numba.carray(ud, (MESSAGE,), dtype=np.uint8)
    text = numba.carray(msg, (MESSAGE,), dtype=np.uint8)
    k = 0
    while k < MESSAGE - 1:
        b = text[k]  # the message's bytes up to its NUL, one at a time: never read past it
        if b == 0:
            break
        out[k] = b
        k += 1
    out[k] = 0

