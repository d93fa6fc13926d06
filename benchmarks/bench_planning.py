"""Benchmark: planning on large gridworlds (run with `make bench`).

The goal for the foundation is value iteration on a 100 x 100 grid "well under a second" on a
laptop-class machine. Timings are printed, never asserted: they belong here, not in unit tests.
"""

import time

import numpy as np

from companion.evaluation import evaluate_policy
from companion.worlds.gridworld import GridWorld
from companion.planning import policy_evaluation, value_iteration


def best_of(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    print(f"{'grid':>10} {'slip':>5} {'states':>7} {'VI sweeps':>9} {'VI s':>7} {'s/sweep':>9} "
          f"{'PE s':>7} {'eval s':>7} {'MB tables':>9}")
    for n, slip in [(50, 0.0), (100, 0.0), (100, 0.2), (200, 0.0)]:
        world = GridWorld((n, n), start=(0, 0), goals=[(n - 1, n - 1)], traps=[(n // 2, n // 2)],
                          slip=slip)
        t_vi, res = best_of(lambda: value_iteration(world))
        t_pe, _ = best_of(lambda: policy_evaluation(world, res.policy))
        t_ev, ev = best_of(lambda: evaluate_policy(world, res.policy, max_steps=4 * n))
        mb = (world.next_states.nbytes + world.probs.nbytes) / 2**20
        print(f"{n:>4}x{n:<5} {slip:>5.2f} {world.n_states:>7} {res.n_iter:>9} {t_vi:>7.3f} "
              f"{t_vi / res.n_iter:>9.2e} {t_pe:>7.3f} {t_ev:>7.3f} {mb:>9.2f}")
        assert res.converged and np.isfinite(ev.mean_return)


if __name__ == "__main__":
    main()
