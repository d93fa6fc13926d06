"""R's LINPACK least squares (``dqrdc2`` + ``dqrsl``) compiled, bit for bit the numpy port.

:func:`companion.rstats.glm_binomial_fit` is the readable port of R's ``glm.fit``; its QR
(``_dqrdc2``, ``_dqrsl_coef``) spends most of its time in Python's and numpy's per-call
overhead, a few hundred calls per IRLS iteration on small arrays. This module runs the same
QR and back-solve for a stack of weighted designs (one per class of a one-vs-rest fit) as one
compiled numba function, with the same floating-point operations in the same order:

- every dot product and matrix-vector product is the very BLAS call numpy makes in the port
  (numpy's own OpenBLAS, found at run time; same routine, shapes, strides and scalars), so
  its summation order, hence its bits, are the port's;
- element-wise updates are single IEEE operations (numba adds no fused multiply-adds unless
  asked to), and the norm downdate squares with the C library's ``pow``, as the port's Python
  floats do.

:func:`_irls_step` also forms each IRLS iteration's working response and weights in front of
the QR. After it, :meth:`Kernel.link_deviance` computes the inverse link and the deviance:
compiled element-wise steps around numpy's own ``exp``, ``log`` and row sums, because numpy's
SIMD ``exp`` and ``log`` round differently from the C library's in the last bit, and numpy
sums pairwise. Few numpy calls per iteration, on whole (classes, rows) arrays, keep Python's
overhead small.

Importing this module imports numba, so :mod:`companion.rstats` imports it only when a fit
needs it. :func:`kernel` returns ``None`` when numpy's BLAS cannot be located (the kernel uses
its 64-bit-integer CBLAS, as in pip's numpy) or the compiled code does not reproduce the port on
a self-check; the caller then fits one class at a time with the port, slower and with the same
bits. The compiled code is cached on disk by numba (``__pycache__``), so only the first process
pays for compiling it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

# CBLAS enums (cblas.h): numpy's vector @ matrix is a row-major, transposed gemv
_ROW_MAJOR, _TRANS = 101, 112

# where pip's numpy keeps its bundled OpenBLAS, and the names of its 64-bit-integer CBLAS
_LIB_DIRS = ("numpy.libs", os.path.join("numpy", ".dylibs"))
_SYMBOLS = (("scipy_cblas_ddot64_", "scipy_cblas_dgemv64_"), ("cblas_ddot64_", "cblas_dgemv64_"))


def _numpy_blas():
    """``(ddot, dgemv)``: ctypes functions of the BLAS numpy calls, or ``None``."""
    from threadpoolctl import threadpool_info

    site = os.path.dirname(os.path.dirname(os.path.abspath(np.__file__)))
    paths = [info["filepath"] for info in threadpool_info() if info.get("user_api") == "blas"]
    # numpy's own copy first: scipy and others may load a second BLAS into the process
    paths.sort(key=lambda p: not any(os.path.abspath(p).startswith(os.path.join(site, d))
                                     for d in _LIB_DIRS))
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:  # pragma: no cover
            continue
        for dot_name, gemv_name in _SYMBOLS:
            if hasattr(lib, dot_name) and hasattr(lib, gemv_name):
                return getattr(lib, dot_name), getattr(lib, gemv_name)
    return None  # pragma: no cover -- pip's numpy bundles it


# Calls through function addresses passed as integers: the compiled code holds no
# process-specific pointer, so numba can cache it on disk.
_F64, _I32, _I64 = ir.DoubleType(), ir.IntType(32), ir.IntType(64)
_PTR = _F64.as_pointer()


@intrinsic
def _ddot(typingctx, fn, n, x, incx, y, incy):
    """``cblas_ddot(n, x, incx, y, incy)`` at address ``fn`` (all arguments int64)."""
    def codegen(context, builder, signature, args):
        fn, n, x, incx, y, incy = args
        f = builder.inttoptr(fn, ir.FunctionType(_F64, [_I64, _PTR, _I64, _PTR, _I64]).as_pointer())
        return builder.call(f, [n, builder.inttoptr(x, _PTR), incx, builder.inttoptr(y, _PTR), incy])
    return types.float64(*([types.int64] * 6)), codegen


@intrinsic
def _gemv_t(typingctx, fn, m, n, a, lda, x, incx, y):
    """numpy's ``v @ A`` for a row-major ``A`` (m, n):
    ``cblas_dgemv(RowMajor, Trans, m, n, 1, A, lda, v, incx, 0, y, 1)``."""
    def codegen(context, builder, signature, args):
        fn, m, n, a, lda, x, incx, y = args
        fnty = ir.FunctionType(ir.VoidType(), [_I32, _I32, _I64, _I64, _F64, _PTR, _I64, _PTR,
                                               _I64, _F64, _PTR, _I64])
        f = builder.inttoptr(fn, fnty.as_pointer())
        builder.call(f, [ir.Constant(_I32, _ROW_MAJOR), ir.Constant(_I32, _TRANS), m, n,
                         ir.Constant(_F64, 1.0), builder.inttoptr(a, _PTR), lda,
                         builder.inttoptr(x, _PTR), incx, ir.Constant(_F64, 0.0),
                         builder.inttoptr(y, _PTR), ir.Constant(_I64, 1)])
        return context.get_dummy_value()
    return types.none(*([types.int64] * 8)), codegen


@intrinsic
def _pow(typingctx, fn, x, y):
    """The C library's ``pow(x, y)`` at address ``fn`` (LLVM would turn its own into x * x)."""
    def codegen(context, builder, signature, args):
        fn, x, y = args
        f = builder.inttoptr(fn, ir.FunctionType(_F64, [_F64, _F64]).as_pointer())
        return builder.call(f, [x, y])
    return types.float64(types.int64, types.float64, types.float64), codegen


def _vector_axpy_pair(width):
    """An intrinsic ``f(x, t, v, off)``: for the ``width`` doubles at addresses ``x`` and
    ``x + off`` (bytes), ``x[j] + v * t[j]`` with ``t`` read at ``t`` and ``t + off``.

    Both vectors are loaded before either is stored, so when they overlap (``off`` less than
    ``width`` doubles) every entry is still computed once from its old value. Each lane is one
    IEEE multiply then one IEEE add (no fast-math flags, so LLVM fuses nothing): the scalar
    loop's bits. numba vectorises no loop as short as a row of a design, so this does it.
    """
    vec = ir.VectorType(_F64, width)
    lanes = ir.Constant(ir.VectorType(_I32, width), [0] * width)

    @intrinsic
    def axpy_pair(typingctx, x, t, v, off):
        def codegen(context, builder, signature, args):
            xa, ta, v, off = args
            ptrs = [builder.inttoptr(a, vec.as_pointer())
                    for a in (xa, builder.add(xa, off), ta, builder.add(ta, off))]
            x1, x2, t1, t2 = (builder.load(q, align=8) for q in ptrs)
            splat = builder.insert_element(ir.Constant(vec, ir.Undefined), v,
                                           ir.Constant(_I32, 0))
            splat = builder.shuffle_vector(splat, ir.Constant(vec, ir.Undefined), lanes)
            builder.store(builder.fadd(x1, builder.fmul(splat, t1)), ptrs[0], align=8)
            builder.store(builder.fadd(x2, builder.fmul(splat, t2)), ptrs[1], align=8)
            return context.get_dummy_value()
        return types.none(types.int64, types.int64, types.float64, types.int64), codegen
    return axpy_pair


_axpy_pair4 = _vector_axpy_pair(4)
_axpy_pair8 = _vector_axpy_pair(8)


@numba.njit(cache=True, error_model="numpy")   # IEEE division, as numpy
def _qr_coef_many(x, y, tol, dot_fn, gemv_fn, pow_fn):
    """dqrdc2 then dqrsl for every class ``c``: ``x[c]`` (n, p) and ``y[c]`` (n,) in place.

    Returns ``(coef, rank, pivot)``; ``coef[c, :rank[c]]`` belongs to columns
    ``pivot[c, :rank[c]]``, the rest is 0. Each operation is the numpy port's, in its order;
    ``x`` is addressed flat (entry ``(i, j)`` of class ``c`` at ``c*n*p + i*p + j``), which
    is how the BLAS calls see it.
    """
    n_c, n, p = x.shape
    xf = x.reshape(n_c * n * p)
    coef = np.zeros((n_c, p))
    ranks = np.zeros(n_c, dtype=np.int64)
    pivots = np.zeros((n_c, p), dtype=np.int64)
    qraux = np.empty(p)
    limit = np.empty(p)
    t = np.empty(p)
    v = np.empty(n)
    item = 8
    x0 = np.int64(x.ctypes.data)
    ta = np.int64(t.ctypes.data)
    for c in range(n_c):
        base = c * n * p
        xa = x0 + base * item                               # address of x[c, 0, 0]
        ya = np.int64(y.ctypes.data) + c * n * item         # y[c, 0]
        pivot = pivots[c]
        for j in range(p):
            pivot[j] = j
            # the port's column norm: sqrt(0. + ddot) over a strided column
            s = 0.0 + _ddot(dot_fn, n, xa + j * item, p, xa + j * item, p)
            qraux[j] = np.sqrt(s)
            limit[j] = (qraux[j] if qraux[j] != 0.0 else 1.0) * tol
        k = p
        for l in range(min(n, p)):
            while l < k and qraux[l] < limit[l]:
                # cycle column l (with its bookkeeping) to the end, row by row
                for i in range(n):
                    r = base + i * p
                    moved = xf[r + l]
                    for jj in range(r + l, r + p - 1):
                        xf[jj] = xf[jj + 1]
                    xf[r + p - 1] = moved
                pv, qv, lv = pivot[l], qraux[l], limit[l]
                for jj in range(l, p - 1):
                    pivot[jj] = pivot[jj + 1]
                    qraux[jj] = qraux[jj + 1]
                    limit[jj] = limit[jj + 1]
                pivot[p - 1], qraux[p - 1], limit[p - 1] = pv, qv, lv
                k -= 1
            if l == n - 1:
                continue
            ll = base + l * p + l                           # flat index of x[c, l, l]
            at = x0 + ll * item
            sq = 0.0 + _ddot(dot_fn, n - l, at, p, at, p)
            if sq == 0.0:                                   # zero column: no step
                continue
            a = xf[ll]
            nrmxl = np.sqrt(sq)
            if a != 0.0:
                nrmxl = np.copysign(nrmxl, a)
            inv = 1.0 / nrmxl
            for r in range(ll, base + n * p, p):            # dscal by the reciprocal
                xf[r] = xf[r] * inv
            diag = a * inv + 1.0
            xf[ll] = diag
            if l + 1 < p:
                q = p - l - 1
                if q == 1:                                  # numpy's (1, m) @ (m, 1) is a dot
                    t[0] = 0.0 + _ddot(dot_fn, n - l, at, p, at + item, p)
                else:
                    _gemv_t(gemv_fn, n - l, q, at + item, p, at, p, ta)
                neg = -diag
                for jj in range(q):
                    t[jj] = t[jj] / neg
                # rest += v t': one multiply and one add per entry, as numpy's; a row's q
                # entries as 8-wide vectors, the last two overlapping, or two 4-wide ones
                end = base + n * p
                if q >= 8:
                    for r in range(ll, end, p):
                        vi = xf[r]
                        o = 0
                        while q - o > 16:
                            _axpy_pair8(x0 + (r + 1 + o) * item, ta + o * item, vi, 0)
                            o += 8
                        _axpy_pair8(x0 + (r + 1 + o) * item, ta + o * item, vi,
                                    (q - 8 - o) * item)
                elif q >= 4:
                    for r in range(ll, end, p):
                        _axpy_pair4(x0 + (r + 1) * item, ta, xf[r], (q - 4) * item)
                else:
                    for r in range(ll, end, p):
                        vi = xf[r]
                        for jj in range(q):
                            xf[r + 1 + jj] = xf[r + 1 + jj] + vi * t[jj]
                # downdate the norms of the columns still in play
                for j in range(l + 1, k):
                    qj = qraux[j]
                    if qj == 0.0:
                        continue
                    tt = 1.0 - _pow(pow_fn, abs(xf[base + l * p + j]) / qj, 2.0)
                    if tt < 1e-6:
                        below = xa + ((l + 1) * p + j) * item
                        qraux[j] = np.sqrt(0.0 + _ddot(dot_fn, n - l - 1, below, p, below, p))
                    else:
                        qraux[j] = qj * np.sqrt(tt)
            qraux[l] = diag
            xf[ll] = -nrmxl
        k = min(k, n)
        ranks[c] = k
        # dqrsl: apply Q' to y ...
        for j in range(min(k, n - 1)):
            if qraux[j] == 0.0:
                continue
            m = n - j
            jj0 = base + j * p + j
            for i in range(m):
                v[i] = xf[jj0 + i * p]
            v[0] = qraux[j]
            d = 0.0 + _ddot(dot_fn, m, np.int64(v.ctypes.data), 1, ya + j * item, 1)
            tj = d / -qraux[j]
            for i in range(m):
                y[c, j + i] = y[c, j + i] + tj * v[i]
        # ... and back-solve R b = Q'y
        for i in range(k):
            coef[c, i] = y[c, i]
        for j in range(k - 1, -1, -1):
            dj = xf[base + j * p + j]
            if dj == 0.0:
                break
            bj = coef[c, j] / dj
            coef[c, j] = bj
            nb = -bj
            for i in range(j):
                coef[c, i] = coef[c, i] + nb * xf[base + i * p + j]
        for i in range(k, p):
            coef[c, i] = 0.0
    return coef, ranks, pivots


@numba.njit(cache=True, error_model="numpy")   # IEEE division, as numpy
def _irls_step(X, eta, mu, mu_eta, Y, tol, dot_fn, gemv_fn, pow_fn):
    """One IRLS step of ``glm.fit`` for every class ``c`` (row of ``Y``), up to the new
    coefficients: working response and weights from ``eta``, ``mu`` and ``mu_eta`` (which
    need ``exp``, so numpy computes them), then the weighted QR and back-solve.

    Returns ``(flag, start, rank, pivot)``: ``flag[c]`` is 1 where the port would stop
    (variance or ``mu.eta`` NaN or zero) and 2 where a coefficient is not finite, else 0;
    ``start[c]`` holds the coefficients in the design's column order.
    """
    n_c, n = Y.shape
    p = X.shape[1]
    flag = np.zeros(n_c, dtype=np.int64)
    xw = np.empty((n_c, n, p))
    zw = np.empty((n_c, n))
    for c in range(n_c):
        for i in range(n):
            m, me = mu[c, i], mu_eta[c, i]
            varmu = m * (1.0 - m)
            if np.isnan(varmu) or varmu == 0.0 or np.isnan(me) or me == 0.0:
                flag[c] = 1
            z = eta[c, i] + (Y[c, i] - m) / me
            w = np.sqrt(me * me / varmu)              # numpy's x ** 2 is x * x
            for j in range(p):
                xw[c, i, j] = X[i, j] * w
            zw[c, i] = z * w
    coef, rank, pivot = _qr_coef_many(xw, zw, tol, dot_fn, gemv_fn, pow_fn)
    start = np.zeros((n_c, p))
    for c in range(n_c):
        for j in range(p):
            if not np.isfinite(coef[c, j]):
                if flag[c] == 0:
                    flag[c] = 2
            start[c, pivot[c, j]] = coef[c, j]
    return flag, start, rank, pivot


@numba.njit(cache=True, error_model="numpy")
def _inverse_link(eta, e, Y, thresh, eps):
    """R's logit ``linkinv`` and ``mu.eta`` for every class from ``eta`` and
    ``e = exp(clip(eta, -thresh, thresh))`` (numpy's ``exp``), entry by entry as the port's
    ``_logit_linkinv`` and ``_logit_mu_eta``; then the arguments of the binomial deviance's two
    logs, ``y / mu`` and ``(1 - y) / (1 - mu)``, for numpy's ``log``.

    Returns ``(mu, mu_eta, valid, args)``: ``valid[c]`` says every ``mu[c]`` is finite and in
    (0, 1) (R's ``validmu``); ``args`` is (2, C, n).
    """
    n_c, n = eta.shape
    mu = np.empty((n_c, n))
    mu_eta = np.empty((n_c, n))
    args = np.empty((2, n_c, n))
    valid = np.ones(n_c, dtype=np.bool_)
    for c in range(n_c):
        for i in range(n):
            x = eta[c, i]
            if x < -thresh:                                 # R clamps exp() at both ends
                tmp, me = eps, eps
            elif x > thresh:
                tmp, me = 1.0 / eps, eps
            else:
                tmp = e[c, i]
                opexp = 1.0 + tmp
                me = tmp / (opexp * opexp)
            m = tmp / (1.0 + tmp)
            mu[c, i], mu_eta[c, i] = m, me
            if not (np.isfinite(m) and 0.0 < m < 1.0):
                valid[c] = False
            y = Y[c, i]
            args[0, c, i] = y / m
            args[1, c, i] = (1.0 - y) / (1.0 - m)
    return mu, mu_eta, valid, args


@numba.njit(cache=True, error_model="numpy")
def _dev_resids(Y, logs):
    """R's binomial ``dev.resids`` from ``logs = log(args)`` of :func:`_inverse_link`:
    ``2 (y log(y / mu) + (1 - y) log((1 - y) / (1 - mu)))``, a term 0 where its ``y`` is."""
    n_c, n = Y.shape
    out = np.empty((n_c, n))
    for c in range(n_c):
        for i in range(n):
            y = Y[c, i]
            y0 = 1.0 - y
            a = y * logs[0, c, i] if y != 0.0 else 0.0
            b = y0 * logs[1, c, i] if y0 != 0.0 else 0.0
            out[c, i] = 2.0 * (a + b)
    return out


class Kernel:
    """The compiled functions, bound to this process's BLAS and ``pow`` addresses."""

    def __init__(self, addresses):
        self._addresses = addresses

    def qr_coef(self, x, y, tol):
        """dqrdc2 + dqrsl on C-contiguous stacks ``x`` (C, n, p) and ``y`` (C, n), both
        overwritten: ``(coef, rank, pivot)``, ``coef[c, :rank[c]]`` for ``pivot[c, :rank[c]]``."""
        return _qr_coef_many(x, y, float(tol), *self._addresses)

    def irls_step(self, X, eta, mu, mu_eta, Y, tol):
        """See :func:`_irls_step`; ``X`` is (n, p), the others (C, n)."""
        arrays = [np.ascontiguousarray(a, dtype=float) for a in (X, eta, mu, mu_eta, Y)]
        return _irls_step(*arrays, float(tol), *self._addresses)


    def link_deviance(self, eta, Y, thresh, eps):
        """``(mu, mu_eta, valid, dev)`` for (C, n) arrays ``eta`` and ``Y``: the port's logit
        inverse link and derivative, R's ``validmu`` per class, and each class's deviance.
        ``exp`` and ``log`` are numpy's, on whole arrays, so their bits are the port's."""
        eta = np.ascontiguousarray(eta, dtype=float)
        Y = np.ascontiguousarray(Y, dtype=float)
        mu, mu_eta, valid, args = _inverse_link(eta, np.exp(np.clip(eta, -thresh, thresh)), Y,
                                                float(thresh), float(eps))
        with np.errstate(divide="ignore", invalid="ignore"):
            logs = np.log(args)
        return mu, mu_eta, valid, np.sum(_dev_resids(Y, logs), axis=1)


def _address(fn):
    return np.int64(ctypes.cast(fn, ctypes.c_void_p).value)


def _self_check(k):
    """The kernel against the numpy port on a few stacks: same bits, or not used."""
    from .rstats import (_DBL_EPSILON, _THRESH, _binomial_dev_resids, _dqrls,
                         _logit_linkinv_mu_eta)

    rng = np.random.default_rng(0)
    # the inverse link and deviance, with R's clamping at both ends and a fractional y
    eta = rng.normal(0.0, 12.0, (3, 50))
    eta[0, :4] = -_THRESH, _THRESH, np.nextafter(_THRESH, np.inf), 0.0
    Y = (rng.random((3, 50)) < 0.5).astype(float)
    Y[2, :5] = 0.25
    mu, mu_eta, _, dev = k.link_deviance(eta, Y, _THRESH, _DBL_EPSILON)
    ref_mu, ref_mu_eta = _logit_linkinv_mu_eta(eta)
    ref_dev = [float(np.sum(_binomial_dev_resids(y, m))) for y, m in zip(Y, ref_mu)]
    if not (np.array_equal(mu, ref_mu) and np.array_equal(mu_eta, ref_mu_eta)
            and dev.tolist() == ref_dev):
        return False
    for n, p in ((7, 3), (40, 11), (97, 6), (60, 30)):
        x = rng.standard_normal((3, n, p))
        x[1, :, 2] = x[1, :, 0] + x[1, :, 1]                    # an aliased column
        y = rng.standard_normal((3, n))
        coef, rank, pivot = k.qr_coef(x.copy(), y.copy(), 1e-11)
        for c in range(3):
            ref, r, piv = _dqrls(x[c], y[c], 1e-11)
            if r != rank[c] or not np.array_equal(piv, pivot[c]) or not np.array_equal(
                    ref, coef[c]):
                return False
    return True


@functools.cache
def kernel():
    """The compiled :class:`Kernel`, or ``None`` where it would not give the port's bits."""
    blas = _numpy_blas()
    libm = ctypes.util.find_library("m")
    if blas is None or libm is None:  # pragma: no cover -- pip's numpy on Linux has both
        return None
    k = Kernel((_address(blas[0]), _address(blas[1]), _address(ctypes.CDLL(libm).pow)))
    return k if _self_check(k) else None
