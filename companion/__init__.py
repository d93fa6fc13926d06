"""companion: the code behind the book *Imitation Learning and Inverse Reinforcement Learning*.

The package has three layers, and one rule between them.

- **The library** (this package's top-level modules): the MDP type, planning, measurement and
  every algorithm of the book. Reusable on problems of your own.
- **The worlds** (:mod:`companion.worlds`): every environment the book uses, one small file
  each. They are :class:`~companion.mdp.TabularMDP` objects built from the library.
- **The studies** (:mod:`companion.studies`): the multi-seed experiments of one page each,
  named after its notebook (``companion/studies/dagger.py`` holds ``book/dagger.ipynb``'s).

The rule: no library or world module imports a study, and a study imports only the library
and the worlds, never another study (``tests/test_layout.py`` checks it). To add an algorithm,
add a library module; to add an experiment to a page, add it to that page's study.

Library modules, by what they hold.

The setting

- :mod:`companion.mdp` -- the tabular MDP type (sparse successor tables, S x A x K).
- :mod:`companion.features` -- state feature maps ``phi(s)``.

Solving and measuring

- :mod:`companion.planning` -- value iteration, greedy policies, exact policy evaluation.
- :mod:`companion.soft` -- soft (maximum-entropy) value iteration.
- :mod:`companion.occupancy` -- state visitation, occupancy measures, feature expectations.
- :mod:`companion.demos` -- rollouts and demonstration data sets.
- :mod:`companion.evaluation` -- exact task performance (success, return) and action accuracy.
- :mod:`companion.compounding` -- compounding error measured exactly, log-log slopes, cloning
  protocols on the corridor.

Learning from demonstrations and preferences

- :mod:`companion.cloning` -- behavioural cloning with any classifier.
- :mod:`companion.dagger` -- DAgger (dataset aggregation) with beta schedules.
- :mod:`companion.rewards` -- linear rewards, reward transformations, optimality checks.
- :mod:`companion.apprenticeship` -- apprenticeship learning (max-margin, projection).
- :mod:`companion.maxent` -- maximum-entropy and maximum-causal-entropy IRL.
- :mod:`companion.gail` -- tabular generative adversarial imitation learning.
- :mod:`companion.preferences` -- reward learning from trajectory preferences (RLHF in miniature).
- :mod:`companion.rl` -- model-free Q-learning, from scratch or warm-started.

Support

- :mod:`companion.toy_text` -- the Gymnasium bridge: toy-text tables read exactly, the worlds
  as ``gymnasium.Env`` (registered as ``companion/GridWorld-v0`` and so on).
- :mod:`companion.rstats` -- R's random stream and R's ``glm``, to reproduce the source's numbers.
- :mod:`companion.plotting` -- policy arrows and per-cell maps.
- :mod:`companion.reporting` -- rounded tables for the pages.

Worlds (:mod:`companion.worlds`)

- :mod:`companion.worlds.gridworld` -- gridworlds, including the source chapter's 5 x 5 world.
- :mod:`companion.worlds.corridor` -- the tightrope corridor where one mistake is enough to be lost.
- :mod:`companion.worlds.cue_maze` -- a T-maze whose cue is visible only at the start.
- :mod:`companion.worlds.braking_road` -- a car, an obstacle and a tell-tale brake light.
- :mod:`companion.worlds.shortcut` -- a world with a shortcut its demonstrator does not know.

Studies (:mod:`companion.studies`), one per page

- :mod:`companion.studies.gridworld_demo` -- the data-size sweep of the demo page.
- :mod:`companion.studies.behavioural_cloning` -- the remedies for compounding error.
- :mod:`companion.studies.dagger` -- DAgger against cloning over seeds.
- :mod:`companion.studies.irl_ambiguity` -- the exact window of harmless constant offsets.
- :mod:`companion.studies.apprenticeship` -- the Hoeffding rate of feature expectations.
- :mod:`companion.studies.maxent_irl` -- MaxEnt planning against cloning noisy experts.
- :mod:`companion.studies.gail` -- the one-state saddle point with an entropy bonus.
- :mod:`companion.studies.gail_experiments` -- GAIL against cloning, step sizes and reward forms over seeds.
- :mod:`companion.studies.comparison` -- the measured comparison table.
- :mod:`companion.studies.rl_and_rlhf` -- learning curves and preference sweeps.
- :mod:`companion.studies.pitfalls` -- hidden state, causal confusion, the clone's ceiling.
- :mod:`companion.studies.beyond_gridworld` -- the methods on Gymnasium's toy-text environments.

Private helpers: ``companion._checks`` (argument checks shared by every module),
``companion._threads`` (the one BLAS-thread limit, exported as
``companion.one_blas_thread``: pages and tests call it once at the top, the package's
optimiser loops use it as a context manager).
"""

from ._threads import one_blas_thread

__version__ = "0.1.0"
__all__ = ["one_blas_thread"]
