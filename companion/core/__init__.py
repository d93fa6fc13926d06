"""The bottom layer: the MDP type, planning, measurement, demonstrations and the checks.

Core modules import only each other; the layer rule is stated in the Companion reference.
"""
