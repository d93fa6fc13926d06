"""Benchmark: value iteration against QuantEcon's DiscreteDP and a plain numpy loop.

Run with ``make bench`` (which installs requirements-bench.txt, QuantEcon included) or
``.venv/bin/python benchmarks/bench_planning.py``. Timings are printed, never asserted; without
QuantEcon its columns read n/a.

Every solver runs the same sweeps: values start at zero, terminal states are worth 0 (in
QuantEcon, absorbing with reward 0, which keeps them at 0), and a solve stops at the first sweep
whose sup-norm change is below 1e-8 (QuantEcon's ``epsilon`` is set so that its tolerance
``epsilon (1 - beta) / (2 beta)`` is 1e-8). The sweep counts are printed and must agree.

- companion: :func:`companion.core.planning.value_iteration`.
- QuantEcon: ``DiscreteDP`` in its sparse state-action formulation (numba), ``solve(method=
  'value_iteration')``; "first" is building the model plus the first solve (in the first row
  that includes numba's compilation or cache load), "warm" the median of later solves.
- numpy loop: the textbook sweep on the (S, A, K) successor table,
  ``q = r + gamma * (p * v[next]).sum(axis=2)`` and ``v = q.max(axis=1)``.

The last table shows the time per sweep against S x A x K (it should be linear).
"""

import warnings

import numpy as np
from _timing import fmt, median_time
from scipy import sparse

from companion.core.mdp import TabularMDP
from companion.core.planning import value_iteration
from companion.worlds import GridWorld

try:  # a benchmark-only dependency
    from quantecon.markov import DiscreteDP
except ImportError:  # pragma: no cover - the tests run without it
    DiscreteDP = None

TOL = 1e-8


def grid(n):
    """An n x n gridworld: start top left, goal bottom right, one trap in the middle."""
    return GridWorld((n, n), start=(0, 0), goals=[(n - 1, n - 1)], traps=[(n // 2, n // 2)])


def random_sparse_mdp(n_states=20_000, n_actions=4, n_succ=3, seed=0, gamma=0.95):
    """Uniformly random successors, Dirichlet probabilities, normal (S, A) rewards."""
    rng = np.random.default_rng(seed)
    nxt = rng.integers(0, n_states, size=(n_states, n_actions, n_succ))
    probs = rng.dirichlet(np.ones(n_succ), size=(n_states, n_actions))
    return TabularMDP(nxt, rng.normal(size=(n_states, n_actions)), gamma, probs=probs)


def numpy_value_iteration(mdp, tol=TOL, max_iter=10_000):
    """The plain numpy loop: the textbook sweep on the (S, A, K) table."""
    v = np.zeros(mdp.n_states)
    for n_iter in range(1, max_iter + 1):  # noqa: B007  (n_iter is returned after the loop)
        q = mdp.reward + mdp.gamma * (mdp.probs * v[mdp.next_states]).sum(axis=2)
        v_new = np.where(mdp.terminal, 0.0, q.max(axis=1))
        delta = np.max(np.abs(v_new - v))
        v = v_new
        if delta < tol:
            break
    return v, n_iter


def quantecon_model(mdp):
    """The MDP as a DiscreteDP in the state-action formulation (terminal: absorbing, reward 0)."""
    n_s, n_a, n_k = mdp.next_states.shape
    rows = np.repeat(np.arange(n_s * n_a), n_k)
    cols = mdp.next_states.ravel().copy()
    probs = mdp.probs.ravel().copy()
    reward = mdp.reward.ravel().copy()
    term = np.repeat(mdp.terminal, n_a * n_k)
    cols[term] = rows[term] // n_a
    probs[term] = np.where(np.tile(np.arange(n_k), n_s * n_a)[term] == 0, 1.0, 0.0)
    reward[np.repeat(mdp.terminal, n_a)] = 0.0
    q = sparse.csr_matrix((probs, (rows, cols)), shape=(n_s * n_a, n_s))
    return DiscreteDP(reward, q, mdp.gamma, np.repeat(np.arange(n_s), n_a),
                      np.tile(np.arange(n_a), n_s))


def quantecon_solve(ddp):
    beta = ddp.beta
    return ddp.solve(method="value_iteration", v_init=np.zeros(ddp.num_states),
                     epsilon=TOL * 2 * beta / (1 - beta), max_iter=10_000)


def value_iteration_rows(problems, repeats, use_quantecon=True):
    """One row per (name, mdp): times (s), ratios and the sweep counts of the three solvers."""
    return [value_iteration_row(name, mdp, repeats(mdp) if callable(repeats) else repeats,
                                use_quantecon)
            for name, mdp in problems]


def value_iteration_row(name, mdp, reps, use_quantecon=True):
    """The row of one mdp, each solver timed ``reps`` times (QuantEcon's first call once)."""
    t_comp, res = median_time(lambda: value_iteration(mdp, tol=TOL), reps)
    t_np, (v_np, n_np) = median_time(lambda: numpy_value_iteration(mdp), reps)
    row = dict(name=name, states=mdp.n_states, sa_k=mdp.next_states.size, repeats=reps,
               sweeps=res.n_iter, sweeps_numpy=n_np, companion=t_comp, numpy=t_np,
               numpy_equal=bool(np.array_equal(res.values, v_np)),
               qe_first=None, qe_warm=None, sweeps_qe=None, qe_max_diff=None)
    if use_quantecon and DiscreteDP is not None:
        t_first, _ = median_time(lambda: quantecon_solve(quantecon_model(mdp)), 1)
        ddp = quantecon_model(mdp)
        t_warm, out = median_time(lambda: quantecon_solve(ddp), reps)
        row.update(qe_first=t_first, qe_warm=t_warm, sweeps_qe=int(out.num_iter),
                   qe_max_diff=float(np.max(np.abs(out.v - res.values))))
    return row


def sweep_rows(problems, n_sweeps=40, repeats=5):
    """Time per sweep (a fixed number of sweeps, tolerance never met) against S x A x K."""
    rows = []
    for name, mdp in problems:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")            # the cap is hit on purpose
            t, _ = median_time(lambda mdp=mdp: value_iteration(mdp, tol=1e-300, max_iter=n_sweeps),
                               repeats)
        size = mdp.next_states.size
        rows.append(dict(name=name, sa_k=size, per_sweep=t / n_sweeps,
                         ns_per_entry=1e9 * t / n_sweeps / size))
    return rows


def _ratio(a, b):
    return None if a is None or b is None else a / b


def print_value_iteration(rows):
    print("Value iteration, tolerance 1e-8 (medians of the repeats; ratios in the same process)")
    print(f"{'problem':>16} {'S':>7} {'sweeps':>6} {'companion ms':>12} {'QE first ms':>11} "
          f"{'QE warm ms':>10} {'numpy ms':>9} {'comp/QE warm':>12} {'comp/QE first':>13} "
          f"{'comp/numpy':>10} {'reps':>4}")
    for r in rows:
        print(f"{r['name']:>16} {r['states']:>7} {r['sweeps']:>6} {1e3 * r['companion']:>12.1f} "
              f"{fmt(r['qe_first'] and 1e3 * r['qe_first'], '.1f'):>11} "
              f"{fmt(r['qe_warm'] and 1e3 * r['qe_warm'], '.1f'):>10} {1e3 * r['numpy']:>9.1f} "
              f"{fmt(_ratio(r['companion'], r['qe_warm'])):>12} "
              f"{fmt(_ratio(r['companion'], r['qe_first'])):>13} "
              f"{r['companion'] / r['numpy']:>10.2f} {r['repeats']:>4}")
    same = all(r["sweeps"] == r["sweeps_numpy"] and r["numpy_equal"] for r in rows)
    print(f"  same sweeps and bitwise equal values as the numpy loop: {same}")
    if all(r["sweeps_qe"] is not None for r in rows):
        agree = all(r["sweeps_qe"] == r["sweeps"] for r in rows)
        worst = max(r["qe_max_diff"] for r in rows)
        print(f"  same sweeps as QuantEcon: {agree}; largest value difference {worst:.1e}")


def print_sweeps(rows):
    print("Time per sweep against S x A x K (40 sweeps, medians of 5)")
    print(f"{'problem':>16} {'S*A*K':>9} {'ms/sweep':>9} {'ns per entry':>12}")
    for r in rows:
        print(f"{r['name']:>16} {r['sa_k']:>9} {1e3 * r['per_sweep']:>9.3f} "
              f"{r['ns_per_entry']:>12.2f}")


def main():
    problems = [(f"grid {n}x{n}", grid(n)) for n in (50, 100, 200, 400)]
    problems.append(("random S=20000", random_sparse_mdp()))
    reps = {2500: 7, 10_000: 5, 40_000: 3, 160_000: 2, 20_000: 3}
    print_value_iteration(value_iteration_rows(problems, lambda m: reps.get(m.n_states, 3)))
    print()
    scaling = [(f"grid {n}x{n}", grid(n)) for n in (50, 100, 200, 400)]
    scaling += [(f"random S={s} K={k}", random_sparse_mdp(s, 4, k))
                for s, k in ((5000, 3), (20_000, 1), (20_000, 3), (80_000, 3))]
    print_sweeps(sweep_rows(scaling))


if __name__ == "__main__":
    main()
