"""One place for the package's thread policy.

The package's problems are small: a few thousand states, a few hundred parameters. Waking
OpenBLAS's worker threads for them costs far more than the arithmetic (an L-BFGS fit was seen
to slow down a hundredfold on a loaded two-core machine), and the thread count can change the
order of floating-point sums. Optimiser loops therefore run under :func:`one_blas_thread`.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy  # noqa: F401 -- numpy's and scipy's BLAS loaded before the controller looks
import scipy.linalg  # noqa: F401

try:  # threadpoolctl ships with scikit-learn; without it the guard does nothing
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover
    ThreadpoolController = None

__all__ = ["one_blas_thread"]

_controller: Any = None        # a threadpoolctl.ThreadpoolController, made on first use


def one_blas_thread() -> contextlib.AbstractContextManager[Any]:
    """Limit BLAS to one thread: the package's one mechanism for it (a no-op without threadpoolctl).

    Used as a context manager (``with one_blas_thread(): ...``) the limit is lifted on exit.
    Called bare, as a page or a test module does once at the top, the limit holds for the rest
    of the process (threadpoolctl applies it when the object is made). The Makefile's
    ``OPENBLAS_NUM_THREADS=1`` does the same for whole runs, before BLAS starts.
    """
    global _controller
    if ThreadpoolController is None:  # pragma: no cover
        return contextlib.nullcontext()
    if _controller is None:
        # scanning the loaded libraries costs milliseconds on a busy machine; do it once
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")
