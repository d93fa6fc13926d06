"""Benchmark: the R-compatible one-vs-rest glm (the gridworld demo's classifier).

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_glm.py``. Timings are printed,
never asserted.

The demo's cloning sweep fits :class:`companion.rstats.OneVsRestGLM` on row + column one-hot
features of demonstrations of 5 to 160 episodes. The companion runs all classes' IRLS in
lockstep; the reference is the port fitted one class at a time
(:func:`companion.rstats.glm_binomial_fit` per class), which is what ``OneVsRestGLM`` did
before. Both give the same fits bit for bit (checked here and in the tests).
"""

import numpy as np

from companion.demos import collect_demonstrations
from companion.features import row_col_onehot
from companion.worlds import source_gridworld
from companion.planning import value_iteration
from companion.rstats import OneVsRestGLM, glm_binomial_fit

from _timing import median_time


def one_class_at_a_time(X, y):
    design = np.column_stack([np.ones(len(X)), X])
    return [glm_binomial_fit(design, (y == a).astype(float), warn=False) for a in np.unique(y)]


def glm_rows(budgets=(5, 20, 80, 160), seeds=range(5), repeats=3):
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
        t_new, fits = median_time(lambda: [OneVsRestGLM().fit(X, y).fits_ for X, y in problems],
                                  repeats)
        t_old, ref = median_time(lambda: [one_class_at_a_time(X, y) for X, y in problems],
                                 repeats)
        same = all(np.array_equal(a.coefficients, b.coefficients, equal_nan=True)
                   and a.iterations == b.iterations and a.deviance == b.deviance
                   for fa, fb in zip(fits, ref) for a, b in zip(fa, fb))
        rows.append(dict(episodes=n_eps, rows=int(np.mean([len(X) for X, _ in problems])),
                         lockstep=t_new / len(problems), one_at_a_time=t_old / len(problems),
                         iterations=int(np.mean([sum(f.iterations for f in fa) for fa in fits])),
                         identical=same))
    return rows


def print_glm(rows):
    print("OneVsRestGLM fit on the demo's demonstrations (ms per fit, medians)")
    print(f"{'episodes':>8} {'rows':>5} {'IRLS its':>8} {'lockstep':>9} {'one class':>9} "
          f"{'speed-up':>8} {'identical':>9}")
    for r in rows:
        print(f"{r['episodes']:>8} {r['rows']:>5} {r['iterations']:>8} {1e3 * r['lockstep']:>9.2f} "
              f"{1e3 * r['one_at_a_time']:>9.2f} {r['one_at_a_time'] / r['lockstep']:>8.2f} "
              f"{str(r['identical']):>9}")


def main():
    print_glm(glm_rows())


if __name__ == "__main__":
    main()
