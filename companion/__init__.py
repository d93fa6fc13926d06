"""companion: the code behind the book *Imitation Learning and Inverse Reinforcement Learning*.

Modules, by what they hold:

- :mod:`companion.mdp` -- the tabular MDP type (sparse successor tables).
- :mod:`companion.gridworld` -- gridworlds, including the source chapter's 5 x 5 world.
- :mod:`companion.planning` -- value iteration, greedy policies, exact policy evaluation.
- :mod:`companion.demos` -- rollouts and demonstration data sets.
- :mod:`companion.evaluation` -- task performance (success, return) and action accuracy.
- :mod:`companion.features` -- state feature maps.
- :mod:`companion.cloning` -- behavioural cloning with any classifier.
- :mod:`companion.rstats` -- R's random stream and R's ``glm`` logistic regression, to
  reproduce the source chapter's numbers exactly.
- :mod:`companion.plotting` -- policy arrows and visit-count maps.
- :mod:`companion.envs` -- a Gymnasium-style ``reset``/``step`` wrapper.
"""

__version__ = "0.1.0"
