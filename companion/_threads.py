"""One place for the package's thread policy.

The package's problems are small: a few thousand states, a few hundred parameters. Waking
OpenBLAS's worker threads for them costs far more than the arithmetic (an L-BFGS fit was seen
to slow down a hundredfold on a loaded two-core machine), and the thread count can change the
order of floating-point sums. Optimiser loops therefore run under :func:`one_blas_thread`.
"""

from __future__ import annotations

import contextlib

try:  # threadpoolctl ships with scikit-learn; without it the guard does nothing
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover
    threadpool_limits = None

__all__ = ["one_blas_thread"]


def one_blas_thread():
    """A context manager limiting BLAS to one thread (a no-op without threadpoolctl)."""
    if threadpool_limits is None:  # pragma: no cover
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")
