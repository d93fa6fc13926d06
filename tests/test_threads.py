"""companion.core.threads.one_blas_thread: the one way the package limits BLAS threads."""

from threadpoolctl import threadpool_info, threadpool_limits

from companion.core.threads import one_blas_thread


def _blas_threads():
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_one_blas_thread_limits_inside_and_restores_after():
    with threadpool_limits(limits=2, user_api="blas"):      # start from two threads
        assert _blas_threads() and all(n == 2 for n in _blas_threads())
        with one_blas_thread():
            assert all(n == 1 for n in _blas_threads())
        assert all(n == 2 for n in _blas_threads())


def test_one_blas_thread_called_bare_holds_until_restored():
    with threadpool_limits(limits=2, user_api="blas"):
        limiter = one_blas_thread()
        try:
            assert all(n == 1 for n in _blas_threads())
        finally:
            limiter.restore_original_limits()
        assert all(n == 2 for n in _blas_threads())
