"""companion: the code behind the book *Imitation Learning and Inverse Reinforcement Learning*.

Modules, by what they hold.

The setting

- :mod:`companion.mdp` -- the tabular MDP type (sparse successor tables, S x A x K).
- :mod:`companion.gridworld` -- gridworlds, including the source chapter's 5 x 5 world.
- :mod:`companion.corridor` -- the tightrope corridor where one mistake is enough to be lost.
- :mod:`companion.toy_text` -- the Gymnasium bridge: toy-text tables read exactly, worlds as ``gymnasium.Env``.
- :mod:`companion.features` -- state feature maps ``phi(s)``.

Solving and measuring

- :mod:`companion.planning` -- value iteration, greedy policies, exact policy evaluation.
- :mod:`companion.soft` -- soft (maximum-entropy) value iteration.
- :mod:`companion.occupancy` -- state visitation, occupancy measures, feature expectations.
- :mod:`companion.demos` -- rollouts and demonstration data sets.
- :mod:`companion.evaluation` -- exact task performance (success, return) and action accuracy.
- :mod:`companion.rl` -- model-free Q-learning, from scratch or warm-started.

Imitation and inverse RL

- :mod:`companion.cloning` -- behavioural cloning with any classifier.
- :mod:`companion.compounding` -- compounding error measured exactly; the cloning remedies.
- :mod:`companion.dagger` -- DAgger (dataset aggregation) with beta schedules.
- :mod:`companion.rewards` -- linear rewards, reward transformations, optimality checks.
- :mod:`companion.apprenticeship` -- apprenticeship learning (max-margin, projection).
- :mod:`companion.maxent` -- maximum-entropy and maximum-causal-entropy IRL.
- :mod:`companion.gail` -- tabular generative adversarial imitation learning.
- :mod:`companion.preferences` -- reward learning from trajectory preferences (RLHF in miniature).

Support

- :mod:`companion.experiments` -- experiments shared by pages and tests.
- :mod:`companion.rstats` -- R's random stream and R's ``glm``, to reproduce the source's numbers.
- :mod:`companion.plotting` -- policy arrows and per-cell maps.
- :mod:`companion.reporting` -- rounded tables for the pages.
"""

__version__ = "0.1.0"
