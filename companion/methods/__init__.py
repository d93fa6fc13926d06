"""The third layer: every algorithm of the book (imitation, IRL, RL, preferences).

Methods import the core, the worlds and each other, never the support or the studies.
"""
