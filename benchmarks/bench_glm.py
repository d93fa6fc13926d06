"""Benchmark: the R-compatible one-vs-rest glm (the gridworld demo's classifier).

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_glm.py``. Timings are printed,
never asserted.

The demo's cloning sweep fits :class:`companion.rstats.OneVsRestGLM` on row + column one-hot
features of demonstrations of 5 to 160 episodes. Three ways to fit it are timed:

- the port fitted one class at a time (:func:`companion.rstats.glm_binomial_fit` per class);
- ``solver="linpack"`` (the default): all classes' IRLS in lockstep with the QR compiled
  (:mod:`companion._linpack`), bit for bit the port;
- ``solver="grouped"``: the same IRLS on the distinct rows with LAPACK's QR, equal to the port
  up to rounding except where the port keeps a column that is an exact combination of others.

The last columns say whether the lockstep fits are bit for bit the port's, and the share of
grouped fits with the port's rank, pivot and iteration count. Times are CPU time
(``time.process_time``), the steadier measure on a shared machine.

"compiled" is the part of a ``solver="linpack"`` fit spent in its compiled IRLS step (working
weights, QR decomposition and back-solve); the rest is numpy's ``exp`` and ``log`` and Python.

The "BLAS floor" is a lower bound on any implementation that is bit for bit the port: the time
of the BLAS calls whose results the port's bits depend on (column norms, and per Householder
step one dot product and one matrix-vector product, plus the back-solve's dot products, all on
the full weighted design), made from compiled code with nothing else, times the fit's IRLS
iterations. Its last column, one class at a time over the floor, is the largest speed-up a
bit-identical port could reach with the same BLAS.
"""

import time

import numba
import numpy as np

from companion._linpack import _ddot, _gemv_t, kernel
from companion.demos import collect_demonstrations
from companion.features import row_col_onehot
from companion.worlds import source_gridworld
from companion.planning import value_iteration
from companion.rstats import OneVsRestGLM, glm_binomial_fit


def _cpu_time(fn, repeats):
    """Median CPU time (``time.process_time``) of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


@numba.njit(cache=True)
def _port_blas_calls(x, y, dot_fn, gemv_fn):
    """Only the BLAS calls of the compiled port's QR and back-solve on full-rank stacks."""
    n_c, n, p = x.shape
    t = np.empty(p)
    acc = 0.0
    for c in range(n_c):
        xa = np.int64(x.ctypes.data) + c * n * p * 8
        ya = np.int64(y.ctypes.data) + c * n * 8
        for j in range(p):                                  # column norms
            acc += _ddot(dot_fn, n, xa + j * 8, p, xa + j * 8, p)
        for l in range(min(n - 1, p)):                      # each Householder step
            at = xa + (l * p + l) * 8
            acc += _ddot(dot_fn, n - l, at, p, at, p)
            if p - l - 1 == 1:
                acc += _ddot(dot_fn, n - l, at, p, at + 8, p)
            elif p - l - 1 > 1:
                _gemv_t(gemv_fn, n - l, p - l - 1, at + 8, p, at, p, np.int64(t.ctypes.data))
        for j in range(min(p, n - 1)):                      # applying Q' to y
            acc += _ddot(dot_fn, n - j, xa + (j * p + j) * 8, p, ya + j * 8, 1)
    return acc


def blas_seconds_per_iteration(n, p, repeats=200):
    """CPU seconds of the port's BLAS calls for one IRLS iteration of one class on (n, p).

    These are the calls whose results the port's bits depend on, with its operands' shapes
    and strides (the weighted design in C order, so columns are strided): ``p`` column norms,
    then for each Householder step ``l`` a dot product on rows ``l:`` and a vector-matrix
    product against the columns right of ``l``, and the back-solve's dot products. They run
    compiled, as in :mod:`companion._linpack`, on a four-class stack (the demo's), with
    nothing else: the time any bit-identical port must spend, whatever else it does.
    """
    k = kernel()
    rng = np.random.default_rng(0)
    x = rng.standard_normal((4, n, p)) / np.sqrt(n)
    y = rng.standard_normal((4, n))
    dot_fn, gemv_fn, _ = k._addresses
    _port_blas_calls(x, y, dot_fn, gemv_fn)                # compile or load once
    return _cpu_time(lambda: [_port_blas_calls(x, y, dot_fn, gemv_fn)
                              for _ in range(repeats)], 3) / (4 * repeats)


def compiled_step_seconds(problems, repeats):
    """CPU seconds per ``solver="linpack"`` fit spent in its compiled IRLS step (working
    weights, QR and back-solve: :meth:`companion._linpack.Kernel.irls_step`), the part whose
    arithmetic the port's bits fix; the rest is numpy's ``exp``, ``log`` and Python."""
    k = kernel()
    step = k.irls_step
    spent = [0.0]

    def timed(*args):
        t0 = time.process_time()
        out = step(*args)
        spent[0] += time.process_time() - t0
        return out

    k.irls_step = timed                                     # shadows the method, for now
    try:
        for _ in range(repeats):
            for X, y in problems:
                OneVsRestGLM().fit(X, y)
    finally:
        del k.irls_step
    return spent[0] / (repeats * len(problems))


def one_class_at_a_time(X, y):
    design = np.column_stack([np.ones(len(X)), X])
    return [glm_binomial_fit(design, (y == a).astype(float), warn=False) for a in np.unique(y)]


def glm_rows(budgets=(5, 10, 20, 40, 80, 160), seeds=range(5), repeats=3):
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    phi = np.asarray(row_col_onehot(world))
    rows = []
    for n_eps in budgets:
        problems = []
        for seed in seeds:
            demos = collect_demonstrations(world, expert, n_eps,
                                           np.random.default_rng([seed, n_eps]),
                                           epsilon=0.15, max_steps=50)
            problems.append((phi[demos.states], demos.actions))
        ref = [one_class_at_a_time(X, y) for X, y in problems]
        lock = [OneVsRestGLM().fit(X, y).fits_ for X, y in problems]
        grouped = [OneVsRestGLM(solver="grouped").fit(X, y).fits_ for X, y in problems]
        n = len(problems)
        times = {name: _cpu_time(fn, repeats) / n for name, fn in [
            ("one_class", lambda: [one_class_at_a_time(X, y) for X, y in problems]),
            ("linpack", lambda: [OneVsRestGLM().fit(X, y) for X, y in problems]),
            ("grouped", lambda: [OneVsRestGLM(solver="grouped").fit(X, y) for X, y in problems])]}
        times["compiled"] = compiled_step_seconds(problems, repeats)
        # BLAS floor: every class-iteration of the port costs at least its BLAS calls
        per_iteration = {m: blas_seconds_per_iteration(m, problems[0][0].shape[1] + 1)
                         for m in {len(X) for X, _ in problems}}
        floor = float(np.mean([per_iteration[len(X)] * sum(f.iterations for f in fa)
                               for (X, _), fa in zip(problems, ref)]))
        identical = all(np.array_equal(a.coefficients, b.coefficients, equal_nan=True)
                        and a.iterations == b.iterations and a.deviance == b.deviance
                        for fa, fb in zip(lock, ref) for a, b in zip(fa, fb))
        agree = [a.rank == b.rank and a.pivot.tolist() == b.pivot.tolist()
                 and a.iterations == b.iterations
                 for fa, fb in zip(grouped, ref) for a, b in zip(fa, fb)]
        rows.append(dict(episodes=n_eps, rows=int(np.mean([len(X) for X, _ in problems])),
                         iterations=int(np.mean([sum(f.iterations for f in fa) for fa in ref])),
                         identical=identical, grouped_agree=float(np.mean(agree)), floor=floor,
                         **times))
    return rows


def print_glm(rows):
    print("OneVsRestGLM fit on the demo's demonstrations (CPU ms per fit, medians)")
    print(f"{'episodes':>8} {'rows':>5} {'IRLS its':>8} {'one class':>9} {'linpack':>8} "
          f"{'grouped':>8} {'linpack x':>9} {'grouped x':>9} {'identical':>9} {'same rank':>9} "
          f"{'compiled':>8} {'BLAS floor':>10} {'floor x':>7}")
    for r in rows:
        print(f"{r['episodes']:>8} {r['rows']:>5} {r['iterations']:>8} "
              f"{1e3 * r['one_class']:>9.2f} {1e3 * r['linpack']:>8.2f} {1e3 * r['grouped']:>8.2f} "
              f"{r['one_class'] / r['linpack']:>9.2f} {r['one_class'] / r['grouped']:>9.2f} "
              f"{str(r['identical']):>9} {r['grouped_agree']:>9.2f} "
              f"{1e3 * r['compiled']:>8.2f} {1e3 * r['floor']:>10.2f} "
              f"{r['one_class'] / r['floor']:>7.1f}")
    print("x: times faster than one class at a time; identical: linpack bit for bit the port;")
    print("same rank: share of grouped fits with the port's rank, pivot and iteration count;")
    print("compiled: of linpack's time, the compiled IRLS step (weights, QR, back-solve);")
    print("BLAS floor: the port's BLAS calls alone, a lower bound for any bit-identical port;")
    print("floor x: one class at a time over the floor, the most such a port could gain")


def main():
    print_glm(glm_rows())


if __name__ == "__main__":
    main()
