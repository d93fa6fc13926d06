"""Tests for companion.support.toy_text: Gymnasium's tables read exactly, and the companion's worlds as
real Gymnasium environments."""

import warnings
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.error import DeprecatedEnv
from gymnasium.utils.env_checker import check_env

from companion.core.demos import rollout
from companion.core.evaluation import evaluate_policy
from companion.core.mdp import TabularMDP
from companion.core.planning import policy_evaluation, value_iteration
from companion.support.toy_text import (
    COMPANION_ENV_IDS,
    GymnasiumMDP,
    MDPEnv,
    from_gymnasium,
    record_episodes,
    register_envs,
)
from companion.worlds import BrakingRoad, Corridor, CueMaze, GridWorld

UP, DOWN, LEFT, RIGHT = range(4)

TOY_TEXT = [("FrozenLake-v1", {}), ("FrozenLake8x8-v1", {}), ("FrozenLake-v1", {"is_slippery": False}),
            ("CliffWalking-v1", {}), ("CliffWalkingSlippery-v1", {}), ("Taxi-v4", {}),
            ("Taxi-v4", {"is_rainy": True})]


# ---------------------------------------------------------------------------- helpers
def dense_policy_value(u, policy, gamma):
    """V^pi straight from Gymnasium's table, independently of the adapter: Gymnasium's
    episodic return ``E[sum_t gamma^t r_{t+1}]``, where a terminating entry adds its reward and
    nothing after it. One dense linear solve over the nS states."""
    n_s = u.observation_space.n
    p_cont = np.zeros((n_s, n_s))
    r_pi = np.zeros(n_s)
    for s in range(n_s):
        for a in range(u.action_space.n):
            w = policy[s, a]
            for p, s2, r, term in u.P[s][a]:
                r_pi[s] += w * p * r
                if not term:
                    p_cont[s, s2] += w * p
    return np.linalg.solve(np.eye(n_s) - gamma * p_cont, r_pi)


def dense_optimal_value(u, gamma, tol=1e-12):
    """Value iteration on Gymnasium's table itself (dense arrays, termination per entry)."""
    n_s, n_a = u.observation_space.n, u.action_space.n
    p = np.zeros((n_s, n_a, n_s))
    r = np.zeros((n_s, n_a))
    for s in range(n_s):
        for a in range(n_a):
            for q, s2, rew, term in u.P[s][a]:
                r[s, a] += q * rew
                if not term:
                    p[s, a, s2] += q
    v = np.zeros(n_s)
    while True:
        v_new = (r + gamma * p @ v).max(axis=1)
        if np.max(np.abs(v_new - v)) < tol:
            return v_new
        v = v_new


def onehot(policy, n_actions):
    return np.eye(n_actions)[policy]


class TableEnv(gym.Env):
    """A hand-built toy-text environment: steps by its own table P, as Gymnasium's do."""

    metadata = {"render_modes": []}

    def __init__(self, table, n_states, n_actions, isd=None):
        self.P = table
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(n_actions)
        if isd is not None:
            self.initial_state_distrib = np.asarray(isd, dtype=float)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = int(self.np_random.choice(self.observation_space.n, p=self.initial_state_distrib))
        return self.s, {}

    def step(self, a):
        entries = self.P[self.s][a]
        i = self.np_random.choice(len(entries), p=[e[0] for e in entries])
        p, s2, r, term = entries[i]
        self.s = s2
        return s2, float(r), bool(term), False, {}


def hand_table():
    """Three states, two actions, every end-of-episode case.

    - state 0, action 0: a *terminating* move into state 1, a state that is otherwise live;
    - state 0, action 1: the same move, not terminating;
    - state 1, action 0: a *non-terminating* move into state 2, which looks terminal (its own
      entries are terminating self-loops, like FrozenLake's holes);
    - state 1, action 1: duplicate entries (same successor, same flag) that must be merged,
      with different rewards, plus a zero-probability entry;
    - state 2: every action ends the episode where it is, with reward 0.
    """
    return {
        0: {0: [(1.0, 1, 5.0, True)], 1: [(1.0, 1, -1.0, False)]},
        1: {0: [(1.0, 2, 2.0, False)],
            1: [(0.25, 0, 4.0, False), (0.25, 0, 0.0, False), (0.5, 1, -1.0, True), (0.0, 2, 9.0, True)]},
        2: {0: [(1.0, 2, 0.0, True)], 1: [(1.0, 2, 0.0, True)]},
    }


@pytest.fixture(scope="module")
def lake():
    return from_gymnasium(gym.make("FrozenLake8x8-v1"), gamma=0.95)


# ---------------------------------------------------------------------------- values are exact
@pytest.mark.parametrize("env_id, kwargs", TOY_TEXT)
def test_values_equal_an_independent_dense_solve(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    u = env.unwrapped
    mdp = from_gymnasium(env, gamma=0.95)
    n_s, n_a = u.observation_space.n, u.action_space.n
    assert isinstance(mdp, GymnasiumMDP) and mdp.n_observations == n_s
    assert np.array_equal(mdp.observation[:n_s], np.arange(n_s))
    res = value_iteration(mdp, tol=1e-12)
    # The optimal values, and the exact values of the expert and of a random stochastic policy.
    assert np.max(np.abs(res.values[:n_s] - dense_optimal_value(u, 0.95))) < 1e-9
    random_pi = np.random.default_rng(0).dirichlet(np.ones(n_a), size=n_s)
    for pi in (onehot(res.policy[:n_s], n_a), random_pi):
        v = policy_evaluation(mdp, np.vstack([pi, np.full((mdp.n_states - n_s, n_a), 1 / n_a)]))
        assert np.max(np.abs(v[:n_s] - dense_policy_value(u, pi, 0.95))) < 1e-9
    # Expected rewards and start distribution are Gymnasium's.
    r = np.array([[sum(p * rew for p, _, rew, _ in u.P[s][a]) for a in range(n_a)] for s in range(n_s)])
    assert np.allclose(mdp.reward[:n_s], r, atol=1e-12)
    assert np.allclose(mdp.start_dist[:n_s], u.initial_state_distrib) and mdp.start_dist[n_s:].sum() == 0


@pytest.mark.parametrize("env_id, n_episodes", [("FrozenLake8x8-v1", 400), ("CliffWalkingSlippery-v1", 300),
                                                ("Taxi-v4", 200)])
def test_values_equal_gymnasiums_own_returns(env_id, n_episodes):
    """Monte Carlo in the real environment (with gym.make's step cap T) against the exact
    finite-horizon evaluation with max_steps=T: the mean discounted return and the success
    frequency agree within four standard errors (and exactly per episode on deterministic Taxi)."""
    gamma = 0.95
    env = gym.make(env_id, max_episode_steps=200)
    mdp = from_gymnasium(env, gamma=gamma)
    policy = value_iteration(mdp).policy
    ev = evaluate_policy(mdp, policy, starts=np.arange(mdp.n_states), max_steps=200)
    returns, starts, reached = [], [], []
    for ep in range(n_episodes):
        obs, _ = env.reset(seed=10_000 + ep)
        starts.append(obs)
        g, disc = 0.0, 1.0
        while True:
            obs, r, terminated, truncated, _ = env.step(int(policy[obs]))
            g += disc * r
            disc *= gamma
            if terminated or truncated:
                break
        returns.append(g)
        reached.append(terminated and mdp.goals[mdp.terminal_copy[obs]])
    returns, starts = np.array(returns), np.array(starts)
    # Centre each episode on the exact value of its own start (removes the start's variance).
    diff = returns - ev.returns[starts]
    se = diff.std(ddof=1) / np.sqrt(n_episodes)
    if mdp.is_deterministic:
        assert np.max(np.abs(diff)) < 1e-9
    else:
        assert abs(diff.mean()) < 4 * se
        # Success is Bernoulli with the exact probability of each episode's start.
        p = ev.success[starts]
        succ = np.array(reached, dtype=float) - p
        assert abs(succ.mean()) < 4 * np.sqrt(np.mean(p * (1 - p)) / n_episodes)


# ---------------------------------------------------------------------------- termination semantics
def test_termination_is_per_transition():
    mdp = from_gymnasium(TableEnv(hand_table(), 3, 2, isd=[1, 0, 0]), gamma=0.9)
    # Live states 0, 1, 2 keep their indices; the ended-in copies of 1 and 2 follow.
    assert mdp.n_states == 5 and mdp.terminal.tolist() == [False, False, False, True, True]
    assert mdp.observation.tolist() == [0, 1, 2, 1, 2]
    assert mdp.terminal_copy.tolist() == [-1, 3, 4]
    # A terminating move into the otherwise-live state 1 ends the episode ...
    assert mdp.successor_distribution(0, 0).tolist() == [0, 0, 0, 1, 0]
    # ... the same move without the flag does not ...
    assert mdp.successor_distribution(0, 1).tolist() == [0, 1, 0, 0, 0]
    # ... and a move into the terminal-looking state 2 continues, as in Gymnasium.
    assert mdp.successor_distribution(1, 0).tolist() == [0, 0, 1, 0, 0]
    v = policy_evaluation(mdp, np.zeros(5, dtype=int))
    assert v[0] == pytest.approx(5.0) and v[1] == pytest.approx(2.0) and v[2] == 0.0
    traj = rollout(mdp, np.zeros(5, dtype=int), rng=0, start=1)
    assert traj.states.tolist() == [1, 2] and traj.final_state == 4 and traj.terminated
    assert traj.rewards.tolist() == [2.0, 0.0]


def test_duplicate_successors_are_merged_and_zero_probabilities_dropped():
    mdp = from_gymnasium(TableEnv(hand_table(), 3, 2, isd=[1, 0, 0]), gamma=0.9)
    live = mdp.probs[1, 1] > 0
    assert sorted(zip(mdp.next_states[1, 1][live].tolist(), mdp.probs[1, 1][live].tolist())) == \
        [(0, 0.5), (3, 0.5)]
    k0 = int(np.flatnonzero(live & (mdp.next_states[1, 1] == 0))[0])
    assert mdp.transition_reward[1, 1, k0] == pytest.approx(2.0)     # mean of 4 and 0
    assert mdp.reward[1, 1] == pytest.approx(0.25 * 4 + 0.5 * -1)
    assert mdp.n_successors == 2


def test_episodes_agree_with_the_hand_built_environment():
    env = TableEnv(hand_table(), 3, 2, isd=[0.5, 0.5, 0.0])
    mdp = from_gymnasium(env, gamma=0.9)
    ours = MDPEnv(mdp)
    for seed in range(20):
        for e in (env, ours):
            e.reset(seed=seed)
        env.s = ours.state = 1
        seq_gym, seq_ours = [], []
        for e, seq in ((env, seq_gym), (ours, seq_ours)):
            for a in (0, 1, 0):
                obs, r, term, trunc, _ = e.step(a)
                seq.append((obs, r, term))
                if term:
                    break
        # Deterministic branch: 1 -a0-> 2 (live) -a1-> ends in 2.
        assert seq_gym == seq_ours == [(2, 2.0, False), (2, 0.0, True)]


def test_goals_default_and_explicit():
    lake = from_gymnasium(gym.make("FrozenLake-v1"))
    assert lake.observation[lake.goals].tolist() == [15]            # not the holes
    holes = np.flatnonzero(gym.make("FrozenLake-v1").unwrapped.desc.ravel() == b"H")
    mdp = from_gymnasium(gym.make("FrozenLake-v1"), goals=holes)
    assert sorted(mdp.observation[mdp.goals].tolist()) == holes.tolist()
    assert not from_gymnasium(gym.make("FrozenLake-v1"), goals=[]).goals.any()
    with pytest.raises(ValueError, match="goals"):
        from_gymnasium(gym.make("FrozenLake-v1"), goals=[1])        # frozen: never ends there
    taxi = from_gymnasium(gym.make("Taxi-v4"))
    assert taxi.goals.sum() == 4 and taxi.env_id == "Taxi-v4"


def test_start_distribution():
    table = hand_table()
    no_isd = TableEnv(table, 3, 2)
    with pytest.raises(ValueError, match="start="):
        from_gymnasium(no_isd)
    assert from_gymnasium(no_isd, start=1).start_dist.tolist() == [0, 1, 0, 0, 0]
    assert from_gymnasium(no_isd, start=[0.5, 0.5, 0]).start_dist.tolist() == [0.5, 0.5, 0, 0, 0]
    legacy = SimpleNamespace(P=table, nS=3, nA=2, isd=np.array([0.0, 0.0, 1.0]))  # old name
    assert from_gymnasium(legacy).start_state == 2
    with pytest.raises(ValueError, match="initial_state_distrib"):
        from_gymnasium(TableEnv(table, 3, 2, isd=[0.5, 0.0, 0.0]))


def test_deprecated_ids_and_current_ones():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for old in ("Taxi-v3", "CliffWalking-v0", "FrozenLake-v0"):
            with pytest.raises(DeprecatedEnv):
                gym.make(old)
    for current in ("Taxi-v4", "CliffWalking-v1", "CliffWalkingSlippery-v1", "FrozenLake-v1",
                    "FrozenLake8x8-v1"):
        from_gymnasium(gym.make(current))


# ---------------------------------------------------------------------------- bad environments
def with_table(table, **kw):
    return SimpleNamespace(P=table, nS=kw.pop("nS", 3), nA=kw.pop("nA", 2),
                           initial_state_distrib=np.array([1.0, 0, 0]), **kw)


def broken(s, a, entries):
    table = hand_table()
    table[s] = dict(table[s])
    table[s][a] = entries
    return table


@pytest.mark.parametrize("env, exc, match", [
    (gym.make("CartPole-v1"), ValueError, "no transition table"),
    (gym.make("Blackjack-v1"), ValueError, "no transition table"),
    (gym.make("Taxi-v4", fickle_passenger=True), ValueError, "fickle_passenger"),
    (with_table(broken(0, 0, [(0.5, 1, 0.0, True)])), ValueError, r"P\[0\]\[0\] probabilities sum"),
    (with_table(broken(0, 1, [(1.0, 7, 0.0, False)])), ValueError, "next states"),
    (with_table(broken(0, 1, [(1.0, 1.0, 0.0, False)])), ValueError, "next states must be integers"),
    (with_table(broken(0, 1, [(1.0, 1, 0.0)])), ValueError, "entries must be"),
    (with_table(broken(0, 1, [])), ValueError, "empty"),
    (with_table(broken(0, 1, [(1.0, 1, 0.0, "yes")])), ValueError, "booleans"),
    (with_table(broken(0, 1, [(1.0, 1, np.nan, False)])), ValueError, "rewards"),
    (with_table(broken(0, 1, [(1.5, 1, 0.0, False), (-0.5, 2, 0.0, False)])), ValueError, "non-negative"),
    (with_table({0: {0: [(1.0, 0, 0.0, True)]}}), ValueError, "no entry for"),
    (with_table(hand_table(), nS=True), ValueError, "nS"),
    (SimpleNamespace(P=hand_table()), ValueError, "number of states"),
    (SimpleNamespace(P="table", nS=3, nA=2), ValueError, "env.P must map"),
    (SimpleNamespace(P=hand_table(), nS=4, nA=2, observation_space=spaces.Discrete(3)), ValueError,
     "disagrees"),
    (SimpleNamespace(P=hand_table(), observation_space=spaces.Box(0, 1, (2,)), nA=2), ValueError,
     "Discrete"),
    (SimpleNamespace(P=hand_table(), observation_space=spaces.Discrete(3, start=1), nA=2), ValueError,
     "start at 0"),
])
def test_bad_environments_are_rejected(env, exc, match):
    with pytest.raises(exc, match=match):
        from_gymnasium(env)


@pytest.mark.parametrize("gamma, exc", [(1.0, ValueError), ("0.9", TypeError)])
def test_bad_gamma(gamma, exc):
    with pytest.raises(exc, match="gamma"):
        from_gymnasium(gym.make("FrozenLake-v1"), gamma=gamma)


# ---------------------------------------------------------------------------- the companion as Gymnasium
@pytest.mark.parametrize("env_id", sorted(COMPANION_ENV_IDS))
def test_check_env_on_every_registered_world(env_id, registered):
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # check_env's warnings are failures here
        for mode in (None, "ansi"):
            env = gym.make(env_id, render_mode=mode)
            check_env(env.unwrapped, skip_render_check=mode is None)
            assert env.spec.max_episode_steps == 50


def test_check_env_on_adapted_toy_text_and_round_trips(lake):
    env = MDPEnv(lake, render_mode="ansi")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Unregistered, so it has no spec to try other render modes with: the only warning.
        warnings.filterwarnings("ignore", message=".*not having a spec")
        check_env(env)
    assert env.observation_space.n == 64                  # ended-in copies are observed as cells
    # Gymnasium's table of the adapted MDP reads back into the same MDP.
    again = from_gymnasium(env, gamma=lake.gamma)
    for name in ("next_states", "probs", "reward", "terminal", "goals", "start_dist", "observation"):
        assert np.array_equal(getattr(again, name), getattr(lake, name)), name


@pytest.mark.parametrize("world", [GridWorld(slip=0.2), Corridor(length=4), CueMaze(length=2),
                                   BrakingRoad(length=6, brake_steps=2, reaction=(2, 4))],
                         ids=lambda w: type(w).__name__)
def test_round_trip_of_companion_worlds_keeps_values(world):
    mdp = from_gymnasium(MDPEnv(world), gamma=world.gamma)
    policy = value_iteration(world).policy
    v_world = policy_evaluation(world, policy)
    v_back = policy_evaluation(mdp, np.r_[policy, np.zeros(mdp.n_states - world.n_states, int)])
    live = ~world.terminal
    assert np.allclose(v_back[:world.n_states][live], v_world[live], atol=1e-10)
    assert np.allclose(mdp.start_dist[:world.n_states], world.start_dist)


@pytest.fixture
def registered():
    """The companion's worlds registered with Gymnasium (an explicit call)."""
    return register_envs()


def test_importing_the_module_registers_nothing():
    import subprocess
    import sys
    code = ("import gymnasium as gym, companion.support.toy_text as t; "
            "print(any(i in gym.registry for i in t.COMPANION_ENV_IDS))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_registration_is_idempotent_and_makes_worlds():
    assert register_envs() == register_envs() == list(COMPANION_ENV_IDS)
    env = gym.make("companion/GridWorld-v0", desc=["S.", ".G"], slip=0.1)
    assert env.unwrapped.mdp.n_states == 4 and env.unwrapped.mdp.slip == 0.1
    assert gym.make("companion/CueMaze-v0", length=3).unwrapped.mdp.length == 3


def test_expert_episode_terminates_at_the_goal(registered):
    world = GridWorld()
    expert = value_iteration(world).policy
    env = gym.make("companion/GridWorld-v0")
    obs, info = env.reset(seed=0)
    assert obs == 0 and info == {"state": 0}
    rewards, terminated = [], False
    while not terminated:
        obs, reward, terminated, truncated, _ = env.step(int(expert[obs]))
        rewards.append(reward)
        assert not truncated
    assert obs == 24 and rewards == pytest.approx([-0.1] * 7 + [10.0])


def test_adapted_toy_text_maps_the_ended_copy_back(lake):
    env = MDPEnv(lake)
    policy = value_iteration(lake).policy
    obs, _ = env.reset(seed=3)
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(int(policy[obs]))
        if terminated:
            break
    assert terminated and obs in lake.observation[lake.terminal] and info["state"] >= 64
    assert reward == (1.0 if obs == 63 else 0.0)          # FrozenLake pays 1 on entering the goal


def test_step_after_termination_and_before_reset_raise():
    env = MDPEnv(GridWorld.from_map(["SG"]))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(RIGHT)
    env.reset()
    _, reward, terminated, truncated, _ = env.step(RIGHT)
    assert terminated and not truncated and reward == 10.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(RIGHT)
    assert env.reset()[0] == 0 and env.step(LEFT)[0] == 0


def test_truncation_comes_from_the_registered_step_cap(registered):
    env = gym.make("companion/GridWorld-v0", max_episode_steps=3)
    env.reset(seed=1)
    assert [env.step(UP)[2:4] for _ in range(3)] == [(False, False), (False, False), (False, True)]


def test_seeds_reproduce_and_matter():
    env = MDPEnv(GridWorld(slip=0.5))

    def run(seed):
        env.reset(seed=seed)
        return [env.step(RIGHT)[0] for _ in range(3)]

    assert run(9) == run(9)
    assert len({tuple(run(s)) for s in range(8)}) > 1


def test_reset_options_and_start_distribution():
    mdp = TabularMDP([[0], [1], [2]], rewards=[0.0, 1.0, 2.0], gamma=0.9, start=[0.25, 0.75, 0.0])
    env = MDPEnv(mdp)
    env.reset(seed=0)
    starts = np.array([env.reset()[0] for _ in range(2000)])
    assert set(starts.tolist()) == {0, 1} and abs(np.mean(starts == 1) - 0.75) < 0.04
    assert env.reset(options={"state": 2})[0] == 2
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"start": 2})
    with pytest.raises(ValueError, match=r"options\['state'\]"):
        env.reset(options={"state": 3})
    with pytest.raises(TypeError, match="options"):
        env.reset(options=[2])


def test_state_action_rewards_are_paid():
    mdp = TabularMDP([[0, 1], [1, 1]], rewards=np.array([[0.5, 2.0], [0.0, 0.0]]), gamma=0.9,
                     terminal=[1])
    env = MDPEnv(mdp)
    env.reset()
    assert env.step(0)[:3] == (0, 0.5, False)
    assert env.step(1)[:3] == (1, 2.0, True)


@pytest.mark.parametrize("action, exc", [(4, ValueError), (-1, ValueError), (1.0, TypeError)])
def test_bad_action(action, exc):
    env = MDPEnv(GridWorld())
    env.reset()
    with pytest.raises(exc, match="action"):
        env.step(action)


@pytest.mark.parametrize("args, kwargs, exc, match", [
    (("world",), {}, TypeError, "mdp"),
    ((GridWorld(),), dict(render_mode="human"), ValueError, "render_mode"),
])
def test_constructor_errors(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        MDPEnv(*args, **kwargs)


def test_render():
    env = MDPEnv(GridWorld(), render_mode="ansi")
    env.reset()
    env.step(RIGHT)
    assert env.render().splitlines()[0] == "S@..."
    plain = MDPEnv(CueMaze(length=1), render_mode="ansi")
    assert plain.render() == "not started"
    plain.reset(seed=0)
    plain.step(0)
    assert plain.render().endswith("(after forward)")
    with pytest.warns(UserWarning, match="render_mode"):
        assert MDPEnv(GridWorld()).render() is None


# ---------------------------------------------------------------------------- episodes from Gymnasium
def test_record_episodes_follow_the_companion_conventions(lake):
    env = gym.make("FrozenLake8x8-v1", max_episode_steps=30)
    policy = value_iteration(lake).policy
    demos = record_episodes(env, policy, 40, mdp=lake, seed=5)
    assert demos.n_episodes == 40
    for t in demos.trajectories:
        assert len(t) <= 30 and np.array_equal(t.actions, policy[t.states])
        if t.terminated:                                  # ended in the copy of its last cell
            assert lake.terminal[t.final_state] and t.rewards[-1] == float(lake.goals[t.final_state])
        else:                                             # truncated by the step cap
            assert len(t) == 30 and not lake.terminal[t.final_state]
    assert {t.terminated for t in demos.trajectories} == {True, False}
    again = record_episodes(env, policy, 40, mdp=lake, seed=5)
    assert np.array_equal(again.states, demos.states)     # seeded: reproducible
    noisy = record_episodes(env, policy, 40, mdp=lake, seed=5, epsilon=0.5)
    assert np.mean(noisy.actions != policy[noisy.states]) > 0.2


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(mdp=GridWorld()), TypeError, "mdp"),
    (dict(mdp=None), TypeError, "mdp"),
    (dict(epsilon=2.0), ValueError, "epsilon"),
    (dict(n_episodes=0), ValueError, "n_episodes"),
    (dict(env=gym.make("Taxi-v4")), ValueError, "observation space"),
])
def test_record_episodes_errors(lake, kwargs, exc, match):
    args = dict(env=gym.make("FrozenLake8x8-v1"), policy=np.zeros(lake.n_states, int), n_episodes=1,
                mdp=lake)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        record_episodes(args.pop("env"), args.pop("policy"), args.pop("n_episodes"), **args)


# ---------------------------------------------------------------------------- bad inputs of a new user
@pytest.mark.parametrize("seed, exc, match", [
    (-1, ValueError, "seed must be >= 0, got -1"),
    (np.random.default_rng(0), TypeError, r"seed must be None or an integer >= 0 \(it seeds "
                                          r"env.reset, which takes an int\), got Generator"),
    (1.5, TypeError, "seed must be None or an integer"),
    (True, TypeError, "seed must be None or an integer"),
])
def test_record_episodes_checks_the_seed_at_the_door(lake, seed, exc, match):
    env = gym.make("FrozenLake8x8-v1")
    with pytest.raises(exc, match=match):
        record_episodes(env, np.zeros(lake.n_states, int), 1, mdp=lake, seed=seed)


def test_record_episodes_takes_a_numpy_integer_seed(lake):
    env = gym.make("FrozenLake8x8-v1", max_episode_steps=20)
    policy = value_iteration(lake).policy
    a = record_episodes(env, policy, 3, mdp=lake, seed=np.int64(4))   # Gymnasium wants an int
    b = record_episodes(env, policy, 3, mdp=lake, seed=4)
    assert np.array_equal(a.states, b.states)


def test_reset_refuses_a_terminal_state():
    env = MDPEnv(GridWorld())
    with pytest.raises(ValueError, match=r"options\['state'\] must be a non-terminal state .*"
                                         r"got terminal state 24"):
        env.reset(options={"state": 24})


def test_a_start_drawn_in_a_terminal_state_says_why_step_refuses():
    mdp = TabularMDP([[0, 1], [1, 1]], rewards=[0.0, 1.0], gamma=0.9, terminal=[1], start=1)
    env = MDPEnv(mdp)
    assert env.reset(seed=0)[0] == 1
    with pytest.raises(RuntimeError, match="the episode started in terminal state 1"):
        env.step(0)
    env.reset(options={"state": 0})
    assert env.step(1)[2] is True
    with pytest.raises(RuntimeError, match="the episode has terminated; call reset"):
        env.step(1)


@pytest.mark.parametrize("how", ["replace", "with_rewards"])
def test_new_rewards_of_a_gymnasium_world_are_paid_by_the_env(how):
    mdp = from_gymnasium(gym.make("FrozenLake-v1", is_slippery=False))
    rewards = np.full(mdp.n_states, 0.5)
    new = mdp.replace(rewards=rewards) if how == "replace" else mdp.with_rewards(rewards)
    assert isinstance(new, GymnasiumMDP)
    np.testing.assert_array_equal(new.transition_reward, 0.5)
    env = MDPEnv(new)
    env.reset(seed=0)
    assert env.step(2)[1] == 0.5                          # right, from the start: the new reward
    # the other parts of replace still work, and leave the per-successor rewards alone
    other = mdp.replace(gamma=0.5)
    assert other.gamma == 0.5 and other.transition_reward is mdp.transition_reward
