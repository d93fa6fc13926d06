"""R's random stream and R's ``glm`` logistic regression, ported so numbers match R.

Why this module exists
----------------------
The source chapter computes its figures in R: ``set.seed(42)``, ``runif(1) < epsilon`` and
``sample.int(4, 1)`` for exploration, and ``glm(y ~ ., family = binomial())`` fitted one
action versus the rest for behavioural cloning. To check this Python port against the
chapter number by number, the same random draws and the same fitted scores are needed.

numpy's :class:`numpy.random.Generator` gives different, equally valid draws, and a textbook
logistic regression (or scikit-learn's, which is regularised) gives different scores on the
chapter's *separable* data, where the maximum-likelihood estimate does not exist and what is
reported depends entirely on how R's IRLS loop stops. So this module ports, from R's C and
Fortran sources:

- :class:`RRandom` -- ``set.seed`` / ``unif_rand`` (Mersenne-Twister, ``RNG.c``) and
  ``R_unif_index`` with the default ``sample.kind = "Rejection"`` (R >= 3.6), hence
  ``runif``, ``sample.int`` and ``sample``.
- :func:`glm_binomial_fit` -- ``glm.fit`` for ``binomial()`` (logit link, unit weights),
  including the C family functions (``family.c``) and the LINPACK QR with R's limited
  column pivoting (``dqrdc2.f``, ``dqrsl.f``, ``dqrls.f``) that decides which columns are
  aliased (``NA``).
- :class:`OneVsRestGLM` -- the chapter's one-vs-rest classifier with ``predict(type =
  "link")`` scores and ``which.max`` tie-breaking, with a scikit-learn-style interface. Its
  default solver is the port, bit for bit, with the QR compiled (``companion._linpack``);
  ``solver="grouped"`` fits the same model on the design's distinct rows with LAPACK, faster
  still when rows repeat many times (as in large demonstration sets), equal to the port up
  to rounding except where the port keeps an exactly collinear column (see the class).

``RRandom`` and a numpy ``Generator`` are interchangeable wherever the package only calls
``rng.random()`` and ``rng.integers(n)``.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass, field

import numpy as np

from ._checks import check_int

__all__ = ["RRandom", "GLMFit", "GLMWarning", "glm_binomial_fit", "OneVsRestGLM"]


# --------------------------------------------------------------------------------------
# Mersenne-Twister exactly as R's RNG.c uses it
# --------------------------------------------------------------------------------------

_N = 624
_M = 397
_MATRIX_A = 0x9908B0DF
_UPPER_MASK = 0x80000000
_LOWER_MASK = 0x7FFFFFFF
_TEMPERING_MASK_B = 0x9D2C5680
_TEMPERING_MASK_C = 0xEFC60000
_MASK32 = 0xFFFFFFFF
_2_32 = 2.3283064365386963e-10        # 2^-32: MT_genrand's scaling to [0, 1)
_I2_32M1 = 2.328306437080797e-10      # 1/(2^32 - 1): used by R's fixup()


def _twist_reference(mt):
    """Regenerate the 624 state words (pure Python ints; MT19937's reference loop)."""
    mt = list(mt)
    mag01 = (0, _MATRIX_A)
    for kk in range(_N - _M):
        y = (mt[kk] & _UPPER_MASK) | (mt[kk + 1] & _LOWER_MASK)
        mt[kk] = mt[kk + _M] ^ (y >> 1) ^ mag01[y & 1]
    for kk in range(_N - _M, _N - 1):
        y = (mt[kk] & _UPPER_MASK) | (mt[kk + 1] & _LOWER_MASK)
        mt[kk] = mt[kk + (_M - _N)] ^ (y >> 1) ^ mag01[y & 1]
    y = (mt[_N - 1] & _UPPER_MASK) | (mt[0] & _LOWER_MASK)
    mt[_N - 1] = mt[_M - 1] ^ (y >> 1) ^ mag01[y & 1]
    return mt


def _temper_reference(y):
    """MT19937's output tempering of one 32-bit word (pure Python ints)."""
    y ^= y >> 11
    y ^= (y << 7) & _TEMPERING_MASK_B
    y ^= (y << 15) & _TEMPERING_MASK_C
    y ^= y >> 18
    return y & _MASK32


def _twist_numpy(mt):
    """The same regeneration as :func:`_twist_reference`, vectorised on uint32.

    The reference loop is sequential only through ``mt[kk + M - N]`` (a word already
    regenerated), so it splits into blocks of at most ``N - M = 227`` words whose inputs
    are all available: words 0..226 read old words 397..623; 227..453 read new 0..226;
    454..622 read new 227..395; word 623 reads new 396 and new 0. ``mt[kk + 1]`` is always
    still the old word, which is what evaluating the right-hand side first gives.
    """
    mt = np.array(mt, dtype=np.uint32)
    upper, lower, a = np.uint32(_UPPER_MASK), np.uint32(_LOWER_MASK), np.uint32(_MATRIX_A)
    one, zero = np.uint32(1), np.uint32(0)

    def block(lo, hi, src):
        y = (mt[lo:hi] & upper) | (mt[lo + 1:hi + 1] & lower)
        mt[lo:hi] = mt[src:src + (hi - lo)] ^ (y >> one) ^ np.where(y & one, a, zero)

    block(0, _N - _M, _M)                      # kk = 0..226
    block(_N - _M, 2 * (_N - _M), 0)           # kk = 227..453
    block(2 * (_N - _M), _N - 1, _N - _M)      # kk = 454..622
    y = (int(mt[_N - 1]) & _UPPER_MASK) | (int(mt[0]) & _LOWER_MASK)
    mt[_N - 1] = int(mt[_M - 1]) ^ (y >> 1) ^ (_MATRIX_A if y & 1 else 0)
    return mt


def _temper_numpy(mt):
    """Tempering of a whole uint32 block (left shifts drop the high bits, as in C)."""
    y = np.array(mt, dtype=np.uint32)
    y ^= y >> np.uint32(11)
    y ^= (y << np.uint32(7)) & np.uint32(_TEMPERING_MASK_B)
    y ^= (y << np.uint32(15)) & np.uint32(_TEMPERING_MASK_C)
    y ^= y >> np.uint32(18)
    return y


def _fixup(x):
    """R's fixup(): unif_rand() never returns exactly 0 or 1."""
    if x <= 0.0:
        return 0.5 * _I2_32M1
    if 1.0 - x <= 0.0:
        return 1.0 - 0.5 * _I2_32M1
    return x


class RRandom:
    """R's default random number stream: Mersenne-Twister, Inversion, Rejection.

    ``RRandom(seed)`` is ``set.seed(seed)`` in R >= 3.6 with the default ``RNGkind``;
    subsequent calls consume the stream exactly as the corresponding R calls do.

    Parameters
    ----------
    seed : int
        R's seed. R accepts the 32-bit signed range (``-2**31 + 1 .. 2**31 - 1``); it is
        cast to an unsigned 32-bit word, so here ``2**31 .. 2**32 - 1`` are also accepted
        and mean ``set.seed(seed - 2**32)``.

    Notes
    -----
    ``random()`` and ``integers(n)`` have the meaning of the methods of the same name on
    :class:`numpy.random.Generator` (a float in (0, 1), an int in ``[0, n)``), so an
    ``RRandom`` can be passed wherever the package expects an ``rng`` and uses only those.

    Examples
    --------
    >>> rng = RRandom(42)                  # set.seed(42)
    >>> rng.runif(3).round(6).tolist()
    [0.914806, 0.937075, 0.28614]
    >>> RRandom(42).sample_int(10).tolist()    # set.seed(42); sample(1:10)
    [1, 5, 10, 8, 2, 4, 6, 9, 7, 3]
    """

    def __init__(self, seed):
        seed = check_int(seed, "seed", low=-(2**31 - 1), high=2**32 - 1) & _MASK32
        self.seed = seed
        # RNG_Init: initial scrambling, then fill i_seed[0..624] with the LCG.
        for _ in range(50):
            seed = (69069 * seed + 1) & _MASK32
        i_seed = []
        for _ in range(_N + 1):
            seed = (69069 * seed + 1) & _MASK32
            i_seed.append(seed)
        # FixupSeeds(initial = 1): i_seed[0] is mti, set to N so the first draw twists.
        mt = i_seed[1:]
        if not any(mt):  # R would re-seed from the clock; nothing sensible to reproduce
            raise ValueError("seed produced an all-zero Mersenne-Twister state")
        self._mt = np.array(mt, dtype=np.uint32)
        self._mti = _N
        self._block = None   # the 624 doubles of the current twisted block

    # -- the core draw -------------------------------------------------------------------
    def _unif_rand(self):
        if self._mti >= _N:
            self._mt = _twist_numpy(self._mt)
            # (double) y * 2^-32 is exact in float64, so scaling the block at once is exact.
            self._block = (_temper_numpy(self._mt).astype(np.float64) * _2_32).tolist()
            self._mti = 0
        x = self._block[self._mti]
        self._mti += 1
        return _fixup(x)

    def random(self, size=None):
        """R's ``unif_rand()``: a float in (0, 1), or an array of ``size`` of them.

        Examples
        --------
        >>> round(RRandom(1).random(), 7)      # set.seed(1); runif(1)
        0.2655087
        """
        if size is None:
            return self._unif_rand()
        size = check_int(size, "size", low=0)
        return np.array([self._unif_rand() for _ in range(size)], dtype=float)

    def runif(self, n, min=0.0, max=1.0):  # noqa: A002 -- R's argument names
        """R's ``runif(n, min, max)`` as a float array.

        Follows ``runif()`` in R's ``nmath/runif.c``: ``min + (max - min) * u`` (no draw
        at all when ``min == max``).

        Examples
        --------
        >>> RRandom(42).runif(2).round(4).tolist()
        [0.9148, 0.9371]
        """
        n = check_int(n, "n", low=0)
        lo, hi = float(min), float(max)
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
            raise ValueError(f"min and max must be finite with min <= max, got {lo}, {hi}")
        if lo == hi:
            return np.full(n, lo)
        out = np.empty(n)
        for i in range(n):
            u = self._unif_rand()
            while u <= 0.0 or u >= 1.0:   # as runif.c; cannot happen after fixup
                u = self._unif_rand()
            out[i] = lo + (hi - lo) * u
        return out

    # -- integers ------------------------------------------------------------------------
    def _rbits(self, bits):
        # R's rbits(): 16 bits per uniform; note `k <= bits`, so bits = 0 still draws once.
        v = 0
        for _ in range(0, bits + 1, 16):
            v = 65536 * v + int(math.floor(self._unif_rand() * 65536))
        return v & ((1 << bits) - 1)

    def _unif_index(self, n):
        # R_unif_index(dn), sample.kind = "Rejection": draw below the next power of two,
        # reject values >= n. bits is computed in double, as R does.
        if n <= 0:
            return 0
        bits = int(math.ceil(math.log2(float(n))))
        while True:
            dv = self._rbits(bits)
            if dv < n:
                return dv

    def integers(self, n):
        """R's ``R_unif_index(n)``: a uniform Python int in ``[0, n)``.

        ``sample.int(n, 1) - 1`` in R. Unlike numpy's ``Generator.integers`` only the
        single-argument form exists.

        Examples
        --------
        >>> RRandom(42).integers(4)            # set.seed(42); sample.int(4, 1) - 1
        0
        """
        n = check_int(n, "n", low=1)
        return self._unif_index(n)

    def sample_int(self, n, size=None, replace=False):
        """R's ``sample.int(n, size, replace)``: 1-based int64 array.

        Parameters
        ----------
        n : int
            Population ``1..n``.
        size : int, optional
            Number of draws; default ``n`` (a permutation).
        replace : bool, default False

        Notes
        -----
        Ports ``do_sample`` (``random.c``): with replacement, or for ``size < 2``, each draw
        is ``R_unif_index(n) + 1``; otherwise the partial Fisher-Yates on ``0..n-1`` that
        moves the last remaining element into the drawn slot. For ``n > 1e7`` and
        ``size <= n / 2`` without replacement R's ``sample.int`` switches to hashing
        (``do_sample2``: redraw on duplicates); that branch is ported too, but unlike the
        others it has not been checked against R output.

        Examples
        --------
        >>> RRandom(42).sample_int(4, 1).tolist()
        [1]
        """
        n = check_int(n, "n", low=0)
        size = n if size is None else check_int(size, "size", low=0)
        if not isinstance(replace, (bool, np.bool_)):
            raise TypeError(f"replace must be a bool, got {type(replace).__name__}")
        if size > 0 and n == 0:
            raise ValueError("n must be >= 1 when size > 0")
        if not replace and size > n:
            raise ValueError(f"cannot take a sample larger than the population when "
                             f"replace is False (size={size}, n={n})")
        out = np.empty(size, dtype=np.int64)
        if not replace and n > 10**7 and size <= n / 2:
            # do_sample2: draw, redraw (at most 100 times) while the value is a duplicate.
            seen = set()
            for i in range(size):
                for _ in range(100):
                    v = self._unif_index(n) + 1
                    if v not in seen:
                        break
                seen.add(v)
                out[i] = v
            return out
        if replace or size < 2:
            for i in range(size):
                out[i] = self._unif_index(n) + 1
            return out
        x = list(range(n))
        n_left = n
        for i in range(size):
            j = self._unif_index(n_left)
            out[i] = x[j] + 1
            n_left -= 1
            x[j] = x[n_left]
        return out

    def sample(self, x, size=None, replace=False):
        """R's ``x[sample.int(length(x), size, replace)]``: elements of a sequence.

        This is R's ``sample(x)`` for ``length(x) > 1``. R's special case of a single
        number ``n`` (``sample(n)`` permuting ``1:n``) is :meth:`sample_int` here; a
        length-one ``x`` is simply returned (after consuming the draw R would make).

        Examples
        --------
        >>> RRandom(42).sample(["a", "b", "c"]).tolist()
        ['a', 'c', 'b']
        """
        arr = np.asarray(x)
        if arr.ndim != 1:
            raise ValueError(f"x must be a 1-dimensional sequence, got shape {arr.shape}")
        idx = self.sample_int(arr.size, size, replace)
        return arr[idx - 1]

    def __repr__(self):
        return f"RRandom(seed={self.seed}, position={self._mti})"


# --------------------------------------------------------------------------------------
# R's binomial() family, as the C functions in src/library/stats/src/family.c
# --------------------------------------------------------------------------------------

_DBL_EPSILON = float(np.finfo(float).eps)
_THRESH = 30.0
_MTHRESH = -30.0
_INVEPS = 1.0 / _DBL_EPSILON


def _logit_link(mu):
    return np.log(mu / (1.0 - mu))


def _logit_linkinv(eta):
    # clip only guards exp() against overflow warnings; clipped entries are replaced.
    e = np.exp(np.clip(eta, _MTHRESH, _THRESH))
    tmp = np.where(eta < _MTHRESH, _DBL_EPSILON, np.where(eta > _THRESH, _INVEPS, e))
    return tmp / (1.0 + tmp)


def _logit_mu_eta(eta):
    e = np.exp(np.clip(eta, _MTHRESH, _THRESH))
    opexp = 1.0 + e
    return np.where((eta > _THRESH) | (eta < _MTHRESH), _DBL_EPSILON, e / (opexp * opexp))


def _logit_linkinv_mu_eta(eta):
    """``(_logit_linkinv(eta), _logit_mu_eta(eta))``, sharing one ``exp`` when no entry
    needs R's clamping (the same operations, so the same bits)."""
    if np.abs(eta).max(initial=0.0) <= _THRESH:
        e = np.exp(eta)
        opexp = 1.0 + e
        return e / opexp, e / (opexp * opexp)
    return _logit_linkinv(eta), _logit_mu_eta(eta)


def _binomial_variance(mu):
    return mu * (1.0 - mu)


def _y_log_y(y, mu):
    with np.errstate(divide="ignore", invalid="ignore"):
        v = y * np.log(y / mu)
    return np.where(y != 0.0, v, 0.0)


def _binomial_dev_resids(y, mu):
    return 2.0 * (_y_log_y(y, mu) + _y_log_y(1.0 - y, 1.0 - mu))


def _binomial_validmu(mu):
    return bool(np.all(np.isfinite(mu)) and np.all((mu > 0) & (mu < 1)))


# --------------------------------------------------------------------------------------
# LINPACK QR with R's limited pivoting: dqrdc2.f, dqrsl.f, dqrls.f
# --------------------------------------------------------------------------------------

def _nrm2(v):
    # BLAS dnrm2 up to rounding (R's scaled algorithm avoids overflow; not needed here).
    return math.sqrt(float(np.dot(v, v)))


def _dqrdc2(x, tol):
    """R's dqrdc2: Householder QR that moves near-collinear columns to the end.

    A column is "negligible" once its norm, after removing the earlier columns, has fallen
    below ``tol`` times its original norm; it is cycled to the end and the rank ``k`` drops.
    Returns ``(qr, k, qraux, pivot)`` with 0-based ``pivot``.
    """
    x = np.array(x, dtype=float, copy=True)
    n, p = x.shape
    pivot = np.arange(p)
    qraux = np.array([_nrm2(x[:, j]) for j in range(p)])
    work1 = qraux.copy()                        # work(j,1): norm at the last recomputation
    work2 = qraux.copy()                        # work(j,2): original norm (1 if zero)
    work2[work2 == 0.0] = 1.0
    k = p                                       # Fortran's k - 1 (columns >= k cycled out)
    for l in range(min(n, p)):
        while l < k and qraux[l] < work2[l] * tol:
            # move column l (with its bookkeeping) to the end, shifting the rest left
            x[:, l:] = np.roll(x[:, l:], -1, axis=1)
            for arr in (pivot, qraux, work1, work2):
                arr[l:] = np.roll(arr[l:], -1)
            k -= 1
        if l == n - 1:
            continue                            # last row: no transformation needed
        nrmxl = _nrm2(x[l:, l])
        if nrmxl == 0.0:
            continue
        if x[l, l] != 0.0:
            nrmxl = math.copysign(nrmxl, x[l, l])
        x[l:, l] *= 1.0 / nrmxl                 # dscal by the reciprocal, as LINPACK
        x[l, l] += 1.0
        if l + 1 < p:
            v = x[l:, l]
            t = -(v @ x[l:, l + 1:]) / x[l, l]
            x[l:, l + 1:] += np.outer(v, t)
            # downdate the remaining column norms; recompute when cancellation threatens
            for j in range(l + 1, p):
                if qraux[j] == 0.0:
                    continue
                tt = 1.0 - (abs(x[l, j]) / qraux[j]) ** 2
                tt = max(tt, 0.0)
                if abs(tt) < 1e-6:
                    qraux[j] = _nrm2(x[l + 1:, j])
                    work1[j] = qraux[j]
                else:
                    qraux[j] *= math.sqrt(tt)
        qraux[l] = x[l, l]
        x[l, l] = -nrmxl
    return x, min(k, n), qraux, pivot


def _dqrsl_coef(qr, qraux, k, y):
    """dqrsl with job 01100 on the first k columns: apply Q' to y, back-solve R b = Q'y."""
    n = qr.shape[0]
    qty = np.array(y, dtype=float, copy=True)
    ju = min(k, n - 1)
    if ju == 0:                                 # n == 1 (dqrls never calls with k == 0)
        return np.array([qty[0] / qr[0, 0]]) if qr[0, 0] != 0.0 else np.zeros(k)
    for j in range(ju):
        if qraux[j] == 0.0:
            continue
        v = qr[j:, j].copy()
        v[0] = qraux[j]
        t = -(v @ qty[j:]) / v[0]
        qty[j:] += t * v
    b = qty[:k].copy()
    for j in range(k - 1, -1, -1):
        if qr[j, j] == 0.0:                     # info = j; dqrls ignores it
            break
        b[j] /= qr[j, j]
        if j > 0:
            b[:j] += -b[j] * qr[:j, j]
    return b


def _dqrls(x, y, tol):
    """R's Cdqrls/dqrls: least squares by dqrdc2; pivoted-out coefficients are 0.

    Returns ``(coef, rank, pivot)``; ``coef[i]`` belongs to column ``pivot[i]``.
    """
    qr, k, qraux, pivot = _dqrdc2(x, tol)
    coef = np.zeros(x.shape[1])
    if k > 0:
        coef[:k] = _dqrsl_coef(qr, qraux, k, y)
    return coef, k, pivot


# --------------------------------------------------------------------------------------
# The same QR for several weighted copies of one design at once (one-vs-rest fits)
# --------------------------------------------------------------------------------------
#
# OneVsRestGLM fits one binomial GLM per class on the same design. Run one at a time, each
# IRLS iteration of the port is a few hundred numpy calls on small arrays, so Python's
# overhead, not the arithmetic, sets the pace. _glm_binomial_fit_many runs the classes'
# IRLS in lockstep: their QR and back-solve in one compiled call, their inverse link and
# deviance in compiled code around numpy's exp, log and sums (companion._linpack). These are
# the same floating-point operations as the port, in the same order, down to the same BLAS
# calls, so the results are the port's bit for bit. Anything unusual
# (zero weights, non-finite coefficients, divergence), or a machine where the compiled
# kernel is not available, sends a class back to glm_binomial_fit.

def _linpack_kernel():
    """The compiled IRLS pieces (:class:`companion._linpack.Kernel`: the stacked QR and
    back-solve, the inverse link and deviance), or ``None`` (numba missing, or not the port)."""
    try:
        from ._linpack import kernel
    except ImportError:  # pragma: no cover -- numba is a requirement
        return None
    return kernel()


def _glm_binomial_fit_many(X, Y, max_iter, tol):
    """:func:`glm_binomial_fit` (without warnings) for every row of ``Y`` on one design ``X``.

    Runs the IRLS of all responses in lockstep; a response that meets a case the lockstep
    does not cover is refitted alone by :func:`glm_binomial_fit`. Returns a list of GLMFit.
    """
    n, p = X.shape
    n_c = Y.shape[0]
    kernel = _linpack_kernel()
    if p == 0 or n < 2 or kernel is None:
        return [glm_binomial_fit(X, y, max_iter=max_iter, tol=tol, warn=False) for y in Y]
    qr_tol = min(1e-7, tol / 1000.0)
    eta = _logit_link((Y + 0.5) / 2.0)
    mu, mu_eta, _, dev = kernel.link_deviance(eta, Y, _THRESH, _DBL_EPSILON)
    history = [[d] for d in dev.tolist()]              # history[c][-1] is R's devold
    start = np.zeros((n_c, p))
    fits = [None] * n_c
    alone = []                                          # classes refitted one at a time
    act = np.arange(n_c)
    rank = np.full(n_c, p)
    pivot = np.tile(np.arange(p), (n_c, 1))
    for it in range(1, max_iter + 1):
        y = Y[act]
        # working response, weights, weighted QR and back-solve: compiled, the port's bits
        flag, new, k, piv = kernel.irls_step(X, eta[act], mu[act], mu_eta[act], y, qr_tol)
        if np.any(flag):                                # rare: leave it to the port
            alone.extend(act.tolist())
            break
        e = np.matmul(X, new[:, :, None])[:, :, 0]
        m, me, valid, dev = kernel.link_deviance(e, y, _THRESH, _DBL_EPSILON)
        bad = ~np.isfinite(dev) | ~valid
        if np.any(bad):                                 # step halving: leave it to the port
            alone.extend(act[bad].tolist())
        start[act], eta[act], mu[act], mu_eta[act] = new, e, m, me
        rank[act], pivot[act] = k, piv
        done = bad.copy()
        for i, (c, d) in enumerate(zip(act.tolist(), dev.tolist())):
            if bad[i]:
                continue
            converged = abs(d - history[c][-1]) / (abs(d) + 0.1) < tol
            history[c].append(d)
            if converged:
                fits[c] = _glm_result(X, start[c], rank[c], pivot[c], it, True,
                                      eta[c], mu[c], history[c])
                done[i] = True
        act = act[~done]
        if act.size == 0:
            break
    else:
        for c in act:                                   # max_iter reached: not converged
            fits[c] = _glm_result(X, start[c], rank[c], pivot[c], max_iter, False,
                                  eta[c], mu[c], history[c])
    for c in alone:
        fits[c] = glm_binomial_fit(X, Y[c], max_iter=max_iter, tol=tol, warn=False)
    return fits


def _glm_result(X, coef, rank, pivot, it, conv, eta, mu, history):
    # the port's final deviance is the sum over the final mu, that is the last one recorded
    coefficients = np.array(coef, dtype=float)
    if rank < X.shape[1]:
        coefficients[pivot[rank:]] = np.nan
    return GLMFit(coefficients, int(rank), np.asarray(pivot, dtype=np.int64), int(it),
                  bool(conv), False, history[-1], eta.copy(), mu.copy(), tuple(history))


# --------------------------------------------------------------------------------------
# glm.fit
# --------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------
# solver="grouped": the same IRLS on the distinct rows, with LAPACK's QR
# --------------------------------------------------------------------------------------
#
# A cloning design repeats rows: every visit to a state gives that state's feature row, so
# a 1,500-pair demonstration set on a 25-cell grid has at most 25 distinct rows. IRLS gives
# every copy of a row the same eta, mu and weight, so each iteration's weighted
# least-squares problem is the same on the distinct rows weighted by their counts (R users
# know this as glm on grouped binomial data), and the deviance is a count-weighted sum. On
# that small problem one LAPACK QR call for all classes replaces the column-by-column
# LINPACK loop. Rank is decided by dqrdc2's rule (a column is aliased when its residual,
# after the kept columns to its left, is below ``tol`` times its norm), with each residual
# read off the R factor of [kept | aliased | response] rather than downdated step by step.
#
# The arithmetic differs from the port's, so results agree with it up to rounding, not bit
# for bit. On separable data that can matter: late in such a fit the weights span many
# orders of magnitude, and the computed residual of an exactly aliased column is rounding
# error magnified by them, which can exceed R's threshold. Both solvers are exposed; the
# port (every row, norms downdated step by step) more than this one (distinct rows only,
# residuals computed directly). There the two can keep different columns and stop at
# different iterations; the tests and the gridworld demo's exercise 6 measure how often.

_ROW_KEY = np.random.default_rng(20261215).standard_normal(64)


def _distinct_rows(X):
    """``(rows, inverse, counts)`` with ``rows[inverse] == X``; ``counts`` as floats."""
    p = X.shape[1]
    key = _ROW_KEY[:p] if p <= _ROW_KEY.size else np.random.default_rng(p).standard_normal(p)
    # sorting one projection is far cheaper than np.unique(axis=0); equal rows project
    # equally, and the check below catches two distinct rows that happen to meet
    _, first, inverse, counts = np.unique(X @ key, return_index=True, return_inverse=True,
                                          return_counts=True)
    rows = X[first]
    if not np.array_equal(rows[inverse], X):
        rows, inverse, counts = np.unique(X, axis=0, return_inverse=True, return_counts=True)
    return rows, inverse.ravel(), counts.astype(float)


def _rank_residuals(R, r, tail):
    """Each column's residual norm after the kept columns to its left, from the R factor of
    stacks [kept (r) | aliased | ...]: the diagonal for kept columns, and for an aliased one
    the norm of its R entries below the kept columns to its left (``tail`` marks those rows;
    the coordinates are in an orthonormal basis, so no subtraction cancels)."""
    n_r = R.shape[-2]
    kept = np.zeros(R.shape[:-2] + (r,))
    d = min(r, n_r)                             # kept columns past the last row: residual 0
    kept[..., :d] = np.abs(np.diagonal(R, axis1=-2, axis2=-1)[..., :d])
    n_d = tail.shape[1]
    aliased = np.sqrt(np.einsum("...ij,ij->...j", R[..., r:r + n_d] ** 2, tail[:n_r]))
    return kept, aliased


def _order(kept):
    """dqrdc2's final column order for a kept mask, and its tail mask for the aliased."""
    K, D = np.flatnonzero(kept), np.flatnonzero(~kept)
    # rows i >= (kept columns left of an aliased column) hold its residual coordinates
    tail = np.arange(kept.size + 1)[:, None] >= np.searchsorted(K, D)[None, :]
    return K, D, tail


def _kept_columns(rows, qr_tol):
    """The columns dqrdc2's rule keeps in ``rows``: each column whose residual, after the
    kept columns to its left, is at least ``qr_tol`` times its norm."""
    m, p = rows.shape
    norms = np.sqrt(np.einsum("ij,ij->j", rows, rows))
    limit = qr_tol * np.where(norms == 0.0, 1.0, norms)
    padded = rows if m >= p else np.vstack([rows, np.zeros((p - m, p))])
    kept = np.abs(np.diagonal(np.linalg.qr(padded, mode="r"))) >= np.sqrt(qr_tol) * norms
    # A plain QR's guess can be wrong (an aliased column's rounding-noise direction uses up
    # a dimension); put right the leftmost column that breaks the rule until none does.
    # Decisions depend only on columns to the left, so this ends within p rounds.
    for _ in range(p + 1):
        K, D, tail = _order(kept)
        res_k, res_d = _rank_residuals(np.linalg.qr(rows[:, np.concatenate([K, D])],
                                                    mode="r"), K.size, tail)
        wrong = np.concatenate([K[res_k < limit[K]], D[res_d >= limit[D]]])
        if wrong.size == 0:
            return kept
        kept[wrong.min()] = ~kept[wrong.min()]
    raise AssertionError("unreachable: the rank rule settles within p rounds")


def _glm_binomial_fit_grouped(X, Y, max_iter, tol):
    """:func:`glm_binomial_fit` (without warnings) for every row of ``Y`` on one design
    ``X``, by IRLS on the distinct rows of ``X`` with LAPACK's QR (see the comment above).
    A class whose fit leaves the cases covered here is refitted by the port. Returns a list
    of GLMFit."""
    n, p = X.shape
    n_c = Y.shape[0]
    port = [False] * n_c
    if p == 0 or n <= p:                        # dqrdc2's short-matrix branches: the port
        return _refit(X, Y, [True] * n_c, None, max_iter, tol)
    qr_tol = min(1e-7, tol / 1000.0)
    rows, inverse, counts = _distinct_rows(X)
    m = rows.shape[0]
    cells = (np.arange(n_c)[:, None] * m + inverse[None, :]).ravel()
    n1 = np.bincount(cells, weights=Y.ravel(), minlength=n_c * m).reshape(n_c, m)
    n0 = counts - n1
    K, D, tail = _order(_kept_columns(rows, qr_tol))
    r = K.size
    if r == 0:
        return _refit(X, Y, [True] * n_c, None, max_iter, tol)
    pivot = np.concatenate([K, D]).astype(np.int64)
    design = rows[:, pivot]
    design2 = design ** 2

    # binomial()$initialize: rows with y = 1 start at mu = 0.75, rows with y = 0 at 0.25
    eta1, eta0 = _logit_link(np.array([0.75, 0.25]))
    (mu1, mu0), (me1, me0) = _logit_linkinv_mu_eta(np.array([eta1, eta0]))
    devold = (n1 * (2.0 * math.log(1.0 / mu1))
              + n0 * (2.0 * math.log(1.0 / (1.0 - mu0)))).sum(axis=1)
    history = np.full((max_iter + 1, n_c), np.nan)
    history[0] = devold
    w1, w0 = me1 ** 2 / (mu1 * (1.0 - mu1)), me0 ** 2 / (mu0 * (1.0 - mu0))
    W = n1 * w1 + n0 * w0                       # each row group's summed squared weights
    S = n1 * (w1 * (eta1 + (1.0 - mu1) / me1)) + n0 * (w0 * (eta0 - mu0 / me0))  # sum w^2 z

    coef, eta, mu = np.zeros((n_c, p)), np.zeros((n_c, m)), np.zeros((n_c, m))
    iters = np.full(n_c, max_iter)
    converged = np.zeros(n_c, dtype=bool)
    act = np.arange(n_c)
    M = np.empty((n_c, m, p + 1))
    for it in range(1, max_iter + 1):
        sw = np.sqrt(W)
        Ma = M[:act.size]
        np.multiply(sw[:, :, None], design, out=Ma[:, :, :p])
        Ma[:, :, p] = S / sw
        R = np.linalg.qr(Ma, mode="r")
        norms = np.sqrt(W @ design2)
        limit = qr_tol * np.where(norms == 0.0, 1.0, norms)
        res_k, res_d = _rank_residuals(R, r, tail)
        # new weights could move a column across R's threshold: then the port decides
        ok = np.all(res_k >= limit[:, :r], axis=1) & np.all(res_d < limit[:, r:], axis=1)
        b = np.linalg.solve(R[:, :r, :r], R[:, :r, p:])[:, :, 0]
        ok &= np.all(np.isfinite(b), axis=1)
        new = np.zeros((act.size, p))
        new[:, K] = b
        e = new @ rows.T
        mm, me = _logit_linkinv_mu_eta(e)
        # the logit's clamped inverse keeps mu inside (0, 1) and mu.eta positive, so R's
        # step-halving and zero-weight branches cannot trigger while eta is finite
        dev = (n1[act] * (2.0 * np.log(1.0 / mm))
               + n0[act] * (2.0 * np.log(1.0 / (1.0 - mm)))).sum(axis=1)
        ok &= np.isfinite(dev)
        history[it, act] = dev
        conv = np.abs(dev - devold[act]) / (np.abs(dev) + 0.1) < tol
        coef[act], eta[act], mu[act], devold[act] = new, e, mm, dev
        iters[act[conv]] = it
        converged[act[conv]] = True
        for c in act[~ok]:
            port[c] = True
        go = ok & ~conv
        act, e, mm, me = act[go], e[go], mm[go], me[go]
        if act.size == 0:
            break
        w2 = me ** 2 / (mm * (1.0 - mm))
        W = counts * w2
        S = w2 * (counts * (e - mm / me) + n1[act] / me)

    eta_rows, mu_rows = eta[:, inverse], mu[:, inverse]
    deviance = np.sum(_binomial_dev_resids(Y, mu_rows), axis=1)
    coef[:, D] = np.nan
    grouped = [GLMFit(coef[c], r, pivot.copy(), int(iters[c]), bool(converged[c]), False,
                      float(deviance[c]), eta_rows[c], mu_rows[c],
                      tuple(history[:iters[c] + 1, c].tolist())) for c in range(n_c)]
    return _refit(X, Y, port, grouped, max_iter, tol)


def _refit(X, Y, port, fits, max_iter, tol):
    """``fits``, with the classes flagged in ``port`` fitted by :func:`glm_binomial_fit`."""
    return [glm_binomial_fit(X, Y[c], max_iter=max_iter, tol=tol, warn=False) if port[c]
            else fits[c] for c in range(Y.shape[0])]


class GLMWarning(RuntimeWarning):
    """The warnings R's ``glm.fit`` gives (non-convergence, fitted 0/1, step halving)."""


@dataclass
class GLMFit:
    """Result of :func:`glm_binomial_fit` (the parts of R's ``glm`` object used here).

    Attributes
    ----------
    coefficients : ndarray (p,)
        In column order of ``X``; ``nan`` for aliased columns (R's ``NA``).
    rank : int
        Number of columns kept by the pivoting QR.
    pivot : ndarray of int (p,)
        0-based column order of the final QR (R's ``qr$pivot - 1``); the first ``rank``
        entries are the kept columns.
    iterations : int
        IRLS iterations run (R's ``iter``).
    converged : bool
        Whether ``|dev - devold| / (|dev| + 0.1) < tol`` was reached.
    boundary : bool
        Whether the last iteration had to halve its step.
    deviance : float
    linear_predictors : ndarray (n,)
        ``eta`` at the returned coefficients.
    fitted_values : ndarray (n,)
        ``mu = linkinv(eta)``.
    deviance_history : tuple of float
        The starting deviance, then the deviance after each iteration.
    """

    coefficients: np.ndarray
    rank: int
    pivot: np.ndarray
    iterations: int
    converged: bool
    boundary: bool
    deviance: float
    linear_predictors: np.ndarray
    fitted_values: np.ndarray
    deviance_history: tuple = field(default_factory=tuple)

    @property
    def aliased(self):
        """Boolean mask of the aliased (``NA``) coefficients."""
        return np.isnan(self.coefficients)

    def predict_link(self, X):
        """``predict(fit, newdata, type = "link")``: ``X[:, kept] @ beta[kept]``.

        As R's ``predict.lm`` on a rank-deficient fit, only the kept columns are used,
        i.e. aliased coefficients count as zero.
        """
        X = _check_matrix(X, "X", min_rows=0)
        if X.shape[1] != self.coefficients.size:
            raise ValueError(f"X must have {self.coefficients.size} columns, got {X.shape[1]}")
        kept = self.pivot[:self.rank]
        return X[:, kept] @ self.coefficients[kept]


def _check_matrix(X, name, *, min_rows=1, ndim=2):
    try:
        X = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array: {exc}") from None
    if X.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {X.shape}")
    if X.shape[0] < min_rows:
        raise ValueError(f"{name} must have at least {min_rows} row(s), got {X.shape[0]}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} must contain only finite values")
    return X


def _check_control(max_iter, tol):
    max_iter = check_int(max_iter, "max_iter", low=1)
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real) or not (0 < tol < math.inf):
        raise ValueError(f"tol must be a positive finite number, got {tol!r}")
    return max_iter, float(tol)


def _halve_step(start, coefold, eta, mu, dev, X, y, max_iter, still_bad, warning, loop, warn):
    """R's glm.fit step halving: move ``start`` halfway back to ``coefold`` until the fit is
    no longer ``still_bad(mu, dev)`` (R's inner loops 1 and 2, with R's messages)."""
    if coefold is None:
        raise FloatingPointError("no valid set of coefficients has been found: "
                                 "please supply starting values")
    warn(warning)
    ii = 1
    while still_bad(mu, dev):
        if ii > max_iter:
            raise FloatingPointError(f"inner loop {loop}; cannot correct step size")
        ii += 1
        start = (start + coefold) / 2.0
        eta = X @ start
        mu = _logit_linkinv(eta)
        dev = float(np.sum(_binomial_dev_resids(y, mu)))
    return start, eta, mu, dev


def glm_binomial_fit(X, y, *, max_iter=25, tol=1e-8, warn=True):
    """R's ``glm.fit(X, y, family = binomial())``: logistic regression by IRLS.

    A line-by-line port of ``glm.fit`` for unit weights and zero offset, because on
    separable data the reported coefficients are wherever IRLS happened to stop.

    Parameters
    ----------
    X : array (n, p)
        Model matrix, *including* an intercept column if one is wanted.
    y : array (n,)
        Responses in {0, 1} (bools allowed).
    max_iter : int, default 25
        ``glm.control(maxit)``.
    tol : float, default 1e-8
        ``glm.control(epsilon)``. The QR tolerance is ``min(1e-7, tol / 1000)``, as in R.
    warn : bool, default True
        Emit R's warnings as :class:`GLMWarning` (did not converge; fitted probabilities
        numerically 0 or 1; step size truncated; stopped at boundary value).

    Returns
    -------
    GLMFit

    Notes
    -----
    Starting values are binomial's ``mustart = (y + 0.5) / 2``, ``eta = logit(mustart)``,
    ``mu = linkinv(eta)``. Each iteration solves the weighted least-squares problem with
    working response ``z = eta + (y - mu) / mu.eta(eta)`` and weights
    ``w = sqrt(mu.eta^2 / V(mu))`` by R's pivoting QR (``dqrdc2``); coefficients of
    columns pivoted out are 0 during the iterations and ``nan`` in the result. A
    non-finite deviance or invalid ``mu`` halves the step towards the previous
    coefficients. Iteration stops when ``|dev - devold| / (|dev| + 0.1) < tol``.

    Examples
    --------
    >>> X = np.column_stack([np.ones(6), [0., 1, 2, 3, 4, 5]])
    >>> fit = glm_binomial_fit(X, [0, 0, 1, 0, 1, 1])
    >>> fit.converged, fit.iterations, fit.coefficients.round(4).tolist()
    (True, 5, [-3.0351, 1.214])
    """
    X = _check_matrix(X, "X")
    y = _check_matrix(y, "y", min_rows=0, ndim=1)
    if y.shape[0] != X.shape[0]:
        raise ValueError(f"y must have one entry per row of X ({X.shape[0]}), got {y.shape[0]}")
    if not np.all((y == 0.0) | (y == 1.0)):
        raise ValueError("y must contain only 0 and 1")
    max_iter, tol = _check_control(max_iter, tol)
    n, p = X.shape

    def _warn(msg):
        if warn:
            warnings.warn(msg, GLMWarning, stacklevel=3)

    # binomial()$initialize with weights 1, then eta <- linkfun(mustart); mu <- linkinv(eta)
    mustart = (y + 0.5) / 2.0
    eta = _logit_link(mustart)
    mu = _logit_linkinv(eta)
    devold = float(np.sum(_binomial_dev_resids(y, mu)))

    if p == 0:                                  # R's EMPTY model: eta = offset = 0
        eta = np.zeros(n)
        mu = _logit_linkinv(eta)
        dev = float(np.sum(_binomial_dev_resids(y, mu)))
        return GLMFit(np.zeros(0), 0, np.zeros(0, dtype=np.int64), 0, True, False, dev,
                      eta, mu, (devold, dev))

    qr_tol = min(1e-7, tol / 1000.0)
    start = np.zeros(p)
    coef = coefold = None
    conv = boundary = False
    rank, pivot = p, np.arange(p)
    history = [devold]
    it = 0
    for it in range(1, max_iter + 1):
        varmu = _binomial_variance(mu)
        if np.any(np.isnan(varmu)):
            raise FloatingPointError("NAs in V(mu)")
        if np.any(varmu == 0):
            raise FloatingPointError("0s in V(mu)")
        mu_eta_val = _logit_mu_eta(eta)
        if np.any(np.isnan(mu_eta_val)):
            raise FloatingPointError("NAs in d(mu)/d(eta)")
        good = mu_eta_val != 0                  # drop observations whose weight is zero
        if not np.any(good):
            conv = False
            _warn(f"no observations informative at iteration {it}")
            break
        z = eta[good] + (y - mu)[good] / mu_eta_val[good]
        w = np.sqrt(mu_eta_val[good] ** 2 / varmu[good])
        fit_coef, rank, pivot = _dqrls(X[good] * w[:, None], z * w, qr_tol)
        if not np.all(np.isfinite(fit_coef)):
            conv = False
            _warn(f"non-finite coefficients at iteration {it}")
            break
        start = start.copy()
        start[pivot] = fit_coef
        eta = X @ start
        mu = _logit_linkinv(eta)
        dev = float(np.sum(_binomial_dev_resids(y, mu)))
        boundary = False
        if not math.isfinite(dev):              # divergence: halve towards coefold
            start, eta, mu, dev = _halve_step(start, coefold, eta, mu, dev, X, y, max_iter,
                                              lambda mu, dev: not math.isfinite(dev),
                                              "step size truncated due to divergence", 1, _warn)
            boundary = True
        if not _binomial_validmu(mu):           # fitted values outside (0, 1)
            start, eta, mu, dev = _halve_step(start, coefold, eta, mu, dev, X, y, max_iter,
                                              lambda mu, dev: not _binomial_validmu(mu),
                                              "step size truncated: out of bounds", 2, _warn)
            boundary = True
        history.append(dev)
        if abs(dev - devold) / (abs(dev) + 0.1) < tol:
            conv = True
            coef = start
            break
        devold = dev
        coef = coefold = start

    if coef is None:                            # R would fail with "object 'coef' not found"
        raise FloatingPointError("glm.fit stopped before any valid coefficients were found")
    if not conv:
        _warn("glm.fit: algorithm did not converge")
    if boundary:
        _warn("glm.fit: algorithm stopped at boundary value")
    eps10 = 10 * _DBL_EPSILON
    if np.any(mu > 1 - eps10) or np.any(mu < eps10):
        _warn("glm.fit: fitted probabilities numerically 0 or 1 occurred")
    coefficients = np.array(coef, dtype=float)
    if rank < p:
        coefficients[pivot[rank:]] = np.nan
    return GLMFit(coefficients, int(rank), np.asarray(pivot, dtype=np.int64), int(it),
                  bool(conv), bool(boundary), float(np.sum(_binomial_dev_resids(y, mu))),
                  eta, mu, tuple(history))


# --------------------------------------------------------------------------------------
# The chapter's one-vs-rest classifier
# --------------------------------------------------------------------------------------

class OneVsRestGLM:
    """One ``glm(y == a ~ ., family = binomial())`` per class; predict by the largest link.

    The source chapter's classifier::

        for (a in sort(unique(y))) models[[a]] <- glm((y == a) ~ ., family = binomial())
        scores <- sapply(acts, function(a) predict(models[[a]], newx, type = "link"))
        acts[which.max(scores)]

    Parameters
    ----------
    fit_intercept : bool, default True
        Prepend a column of ones (R's ``~ .``); ``False`` is ``~ . - 1``.
    max_iter : int, default 25
        ``glm.control(maxit)``.
    tol : float, default 1e-8
        ``glm.control(epsilon)``.
    solver : {"linpack", "grouped"}, default "linpack"
        ``"linpack"`` runs R's own algorithm, :func:`glm_binomial_fit`, bit for bit: all
        classes' IRLS in lockstep, their QR compiled with numba on numpy's own BLAS calls
        (without numba, one class at a time, with the same bits). ``"grouped"`` runs the
        same IRLS and stopping rule on the distinct rows of ``X`` weighted by their counts,
        with LAPACK's QR and R's rank rule applied to residuals computed directly. On the
        gridworld demo's demonstrations it is slower than ``"linpack"`` on small sets and up
        to four times faster on large ones (1,500 rows on 25 cells), and agrees with
        ``"linpack"`` up to rounding, except late in separable fits: there the IRLS weights
        span many orders of magnitude, rounding errors magnified by them can exceed R's
        tolerance, and R's LINPACK QR then sometimes keeps a column that is an exact
        combination of others (which fits do depends on the order of the rows).
        ``"grouped"``, less exposed, kept the design's rank in every such fit tested; the
        two solvers may then stop at different iterations.

    Attributes
    ----------
    classes_ : ndarray
        Sorted distinct labels seen in ``fit``.
    coef_ : ndarray (n_classes, n_features)
        Feature coefficients; ``nan`` where R reports ``NA`` (aliased columns).
    intercept_ : ndarray (n_classes,)
        Intercepts (0 when ``fit_intercept=False``).
    n_iter_, converged_, rank_ : ndarray (n_classes,)
        Per-class IRLS iterations, convergence flags and QR ranks.
    fits_ : list of GLMFit
        The per-class fits, for everything else R reports.
    n_features_in_ : int

    Notes
    -----
    R's warnings (non-convergence, fitted probabilities 0 or 1) are expected on separable
    demonstration data and are not emitted here; inspect ``converged_`` instead.

    Examples
    --------
    >>> X = np.array([[0.], [1], [2], [3], [4], [5]])
    >>> clf = OneVsRestGLM().fit(X, [2, 2, 4, 2, 9, 9])
    >>> clf.classes_.tolist(), clf.predict(X).tolist()
    ([2, 4, 9], [2, 2, 2, 2, 9, 9])
    >>> clf.n_iter_.tolist()              # "9 versus the rest" is separable
    [5, 4, 25]

    Each row fifty times over: the grouped solver fits the 6 distinct rows once,
    and makes the same decisions:

    >>> X50, y50 = np.repeat(X, 50, axis=0), np.repeat([2, 2, 4, 2, 9, 9], 50)
    >>> fast = OneVsRestGLM(solver="grouped").fit(X50, y50)
    >>> fast.n_iter_.tolist(), bool(np.all(fast.predict(X) == clf.predict(X)))
    ([5, 4, 25], True)
    """

    _solvers = {"linpack": _glm_binomial_fit_many, "grouped": _glm_binomial_fit_grouped}

    def __init__(self, fit_intercept=True, max_iter=25, tol=1e-8, solver="linpack"):
        self.fit_intercept = fit_intercept
        self.max_iter = max_iter
        self.tol = tol
        self.solver = solver

    def _design(self, X):
        if self.fit_intercept:
            return np.column_stack([np.ones(X.shape[0]), X])
        return X

    def fit(self, X, y):
        """Fit one binomial GLM per distinct label of ``y``; returns ``self``."""
        if not isinstance(self.fit_intercept, (bool, np.bool_)):
            raise TypeError(f"fit_intercept must be a bool, got {type(self.fit_intercept).__name__}")
        _check_control(self.max_iter, self.tol)
        if not isinstance(self.solver, str) or self.solver not in self._solvers:
            raise ValueError(f"solver must be one of {sorted(self._solvers)}, got {self.solver!r}")
        X = _check_matrix(X, "X")
        y = np.asarray(y)
        if y.ndim != 1:
            raise ValueError(f"y must be 1-dimensional, got shape {y.shape}")
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"y must have one label per row of X ({X.shape[0]}), got {y.shape[0]}")
        if y.dtype.kind in "fc" and not np.all(np.isfinite(y)):
            raise ValueError("y must not contain NaN or infinite labels")
        design = self._design(X)
        classes = np.unique(y)
        # All classes' IRLS in lockstep ("linpack": the same arithmetic as one
        # glm_binomial_fit each)
        fits = self._solvers[self.solver](design, (y[None, :] == classes[:, None]).astype(float),
                        self.max_iter, self.tol)
        beta = np.array([f.coefficients for f in fits]).reshape(len(classes), design.shape[1])
        self.classes_ = classes
        self.fits_ = fits
        self.n_features_in_ = X.shape[1]
        if self.fit_intercept:
            self.intercept_, self.coef_ = beta[:, 0].copy(), beta[:, 1:].copy()
        else:
            self.intercept_, self.coef_ = np.zeros(len(classes)), beta.copy()
        self.n_iter_ = np.array([f.iterations for f in fits])
        self.converged_ = np.array([f.converged for f in fits])
        self.rank_ = np.array([f.rank for f in fits])
        return self

    def _check_X(self, X):
        if not hasattr(self, "fits_"):
            raise RuntimeError("this OneVsRestGLM is not fitted yet; call fit() first")
        X = _check_matrix(X, "X", min_rows=0)
        if X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {X.shape[1]} features, but the model was fitted with "
                             f"{self.n_features_in_}")
        return X

    def decision_function(self, X):
        """Link scores ``predict(models[[a]], X, type = "link")``, shape (n, n_classes).

        Aliased coefficients count as zero (R's ``predict.lm`` uses the kept columns only).
        """
        design = self._design(self._check_X(X))
        return np.column_stack([f.predict_link(design) for f in self.fits_]).reshape(
            design.shape[0], len(self.fits_))

    def predict(self, X):
        """``classes_[which.max(scores)]`` per row: the first maximum wins ties."""
        scores = self.decision_function(X)
        return self.classes_[np.argmax(scores, axis=1)]

    def predict_proba(self, X):
        """Each class's logistic probability ``1 / (1 + exp(-score))``, normalised per row.

        This normalises the separate one-vs-rest fits so rows sum to one; it is not a
        multinomial model and the binary fits' probabilities do not in general sum to one.
        Computed in log space, so very negative scores do not give 0 / 0.
        """
        scores = self.decision_function(X)
        logp = -np.logaddexp(0.0, -scores)
        logp -= logp.max(axis=1, keepdims=True)
        p = np.exp(logp)
        return p / p.sum(axis=1, keepdims=True)
