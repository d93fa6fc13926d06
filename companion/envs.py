"""A Gymnasium-style environment around any :class:`~companion.mdp.TabularMDP`.

The companion's algorithms work on the MDP tables directly, but code written against the
standard ``reset``/``step`` interface (Gymnasium's toy-text environments such as FrozenLake)
can drive the book's worlds through :class:`TabularEnv` without installing Gymnasium:

>>> from companion.worlds.gridworld import GridWorld
>>> env = TabularEnv(GridWorld(), max_steps=50)
>>> obs, info = env.reset(seed=0)
>>> obs
0
>>> obs, reward, terminated, truncated, info = env.step(1)   # down
>>> obs, reward, terminated, truncated
(5, -0.1, False, False)
"""

from __future__ import annotations

import numpy as np

from ._checks import check_int
from .mdp import check_mdp

__all__ = ["TabularEnv"]


class TabularEnv:
    """``reset(seed) -> (obs, info)`` and ``step(a) -> (obs, reward, terminated, truncated, info)``.

    Observations are state indices; ``terminated`` is True on entering a terminal state and
    ``truncated`` when ``max_steps`` steps have been taken.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, mdp, *, max_steps=None):
        check_mdp(mdp)
        self.mdp = mdp
        self.max_steps = None if max_steps is None else check_int(max_steps, "max_steps", low=1)
        self.n_observations, self.n_actions = mdp.n_states, mdp.n_actions
        self._rng = np.random.default_rng()
        self.state = None
        self._t = 0

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.state = self.mdp.sample_start(self._rng)
        self._t = 0
        return self.state, {}

    def step(self, action):
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        if self.mdp.terminal[self.state]:
            raise RuntimeError("the episode has terminated; call reset()")
        a = check_int(action, "action", low=0, high=self.n_actions - 1)
        s2 = self.mdp.sample_next(self.state, a, self._rng)
        reward = float(self.mdp.state_reward[s2] if self.mdp.state_reward is not None
                       else self.mdp.reward[self.state, a])
        self.state, self._t = s2, self._t + 1
        terminated = bool(self.mdp.terminal[s2])
        truncated = bool(self.max_steps is not None and self._t >= self.max_steps and not terminated)
        return s2, reward, terminated, truncated, {}

    def render(self):
        render = getattr(self.mdp, "render", None)
        return render() if render is not None else f"state {self.state}"
