"""Benchmark: R's one-vs-rest glm port (the gridworld demo's classifier) against scikit-learn.

Run with ``make bench`` or ``cd benchmarks && ../.venv/bin/python bench_glm.py``. Timings are
printed, never asserted.

The demo's cloning sweep fits :class:`companion.core.rstats.OneVsRestGLM` (one R ``glm.fit`` per
action, plain numpy, written to be read beside R's sources) on row + column one-hot features of
demonstrations of 5 to 160 episodes. The outside reference is scikit-learn's
``LogisticRegression`` fitted the same way, one action versus the rest, with the solver closest to
R's IRLS (``newton-cholesky``: Newton's method on the log-likelihood), a penalty so small that
the fit is unpenalised in effect (``C = 1e10``; some penalty is needed, since the design with its
intercept is rank deficient and R instead drops aliased columns) and R's iteration cap and
tolerance (25, 1e-8). Times are CPU time per data set (``time.process_time``, the steadier
measure on a shared machine), medians of repeats.

"same clone" is the share of data sets on which both classifiers give the same clone: the same
action in every cell of the grid. Both separate the demonstrated cells; they may differ in cells
the demonstrations never visited, where a separable fit's scores are wherever each solver
stopped.
"""

import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression

from companion.core.demos import collect_demonstrations
from companion.core.planning import value_iteration
from companion.core.rstats import OneVsRestGLM
from companion.worlds import source_gridworld
from companion.worlds.features import row_col_onehot


def _cpu_time(fn, repeats):
    """Median CPU time (``time.process_time``) of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


class SklearnOneVsRest:
    """One scikit-learn ``LogisticRegression`` per action, predicting by the largest score."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        self.models_ = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)     # separable: expected
            for a in self.classes_:
                m = LogisticRegression(C=1e10, solver="newton-cholesky", max_iter=25, tol=1e-8)
                self.models_.append(m.fit(X, (y == a).astype(int)))
        return self

    def predict(self, X):
        scores = np.column_stack([m.decision_function(X) for m in self.models_])
        return self.classes_[np.argmax(scores, axis=1)]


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
        port = [OneVsRestGLM().fit(X, y) for X, y in problems]
        ref = [SklearnOneVsRest().fit(X, y) for X, y in problems]
        n = len(problems)
        port_t = _cpu_time(lambda problems=problems: [OneVsRestGLM().fit(X, y) for X, y in problems],
                           repeats) / n
        ref_t = _cpu_time(lambda problems=problems: [SklearnOneVsRest().fit(X, y) for X, y in problems],
                          repeats) / n
        same = [np.array_equal(a.predict(phi), b.predict(phi)) for a, b in zip(port, ref)]
        rows.append(dict(episodes=n_eps, rows=int(np.mean([len(X) for X, _ in problems])),
                         iterations=int(np.mean([f.n_iter_.sum() for f in port])),
                         port=port_t, sklearn=ref_t, same_clone=float(np.mean(same))))
    return rows


def print_glm(rows):
    print("OneVsRestGLM (R's glm port) against scikit-learn's LogisticRegression, one action")
    print("versus the rest, on the demo's demonstrations (CPU ms per data set, medians)")
    print(f"{'episodes':>8} {'rows':>5} {'IRLS its':>8} {'port':>8} {'sklearn':>8} "
          f"{'port / sklearn':>14} {'same clone':>10}")
    for r in rows:
        print(f"{r['episodes']:>8} {r['rows']:>5} {r['iterations']:>8} "
              f"{1e3 * r['port']:>8.2f} {1e3 * r['sklearn']:>8.2f} "
              f"{r['port'] / r['sklearn']:>14.2f} {r['same_clone']:>10.2f}")
    print("IRLS its: the port's iterations summed over the actions; sklearn: newton-cholesky,")
    print("C = 1e10, max_iter 25, tol 1e-8; same clone: share of data sets whose two clones")
    print("choose the same action in every cell")


def main():
    print_glm(glm_rows())


if __name__ == "__main__":
    main()
