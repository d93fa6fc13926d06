"""Benchmark: one MaxEnt / MCE IRL gradient evaluation on N x N gridworlds.

Run with ``.venv/bin/python benchmarks/bench_maxent.py``. One iteration is what the fitter pays
per step: the soft backward pass over the horizon, the forward pass for the expected state
visitation, and the gradient ``mu_hat - mu(pi_w)``. Deterministic grids, one-hot state features
(a sparse identity, so the feature matrix costs O(S) memory), horizon ``H = 2N``. The target is
30 ms per iteration at N = 40 on the book's 2-core machine. Timings are printed, never asserted.

Memory: the successor table and the per-step tables grow with S * A; the time-varying soft
policy and the soft values are kept for all ``H`` steps (the forward pass needs them), so they
grow with H * S * A; nothing is S x S.
"""

import time

import numpy as np
from scipy import sparse

from companion.worlds.gridworld import GridWorld
from companion._threads import one_blas_thread
from companion.maxent import MaxEntIRL
from companion.occupancy import state_visitation
from companion.soft import soft_value_iteration

from bench_planning import best_of          # same folder: run as a script from the repo root


def main():
    print(f"{'grid':>7} {'S':>6} {'H':>4} {'ms/iter':>8} {'backward':>9} {'forward':>8} "
          f"{'MB succ.':>8} {'MB pi':>7} {'MB V':>6}")
    rng = np.random.default_rng(0)
    for n in (10, 20, 40, 80):
        world = GridWorld((n, n), start=(0, 0), goals=[(n - 1, n - 1)], traps=[(n // 2, n // 2)])
        horizon = 2 * n
        phi = sparse.identity(world.n_states, format="csr")
        irl = MaxEntIRL(phi, horizon=horizon, gamma=1.0)
        w = rng.normal(scale=0.1, size=world.n_states)
        # An expert visitation to match: the soft-optimal one of the true reward.
        true = soft_value_iteration(world, world.state_reward, horizon=horizon, gamma=1.0)
        target = state_visitation(world, true.policy, horizon=horizon, gamma=1.0)
        repeats = 10 if n <= 40 else 3
        with one_blas_thread():
            t_it, (obj, grad) = best_of(lambda: irl.objective(world, w, visitation=target), repeats)
            t_bw, soft = best_of(lambda: soft_value_iteration(world, phi @ w, horizon=horizon,
                                                              gamma=1.0), repeats)
            t_fw, _ = best_of(lambda: state_visitation(world, soft.policy, horizon=horizon,
                                                       gamma=1.0), repeats)
        mb_succ = (world.next_states.nbytes + world.probs.nbytes) / 2**20
        print(f"{n:>3}x{n:<3} {world.n_states:>6} {horizon:>4} {1e3 * t_it:>8.2f} "
              f"{1e3 * t_bw:>9.2f} {1e3 * t_fw:>8.2f} {mb_succ:>8.2f} "
              f"{soft.policy.nbytes / 2**20:>7.2f} {soft.values.nbytes / 2**20:>6.2f}")
        assert np.isfinite(obj) and np.all(np.isfinite(grad))


if __name__ == "__main__":
    main()
