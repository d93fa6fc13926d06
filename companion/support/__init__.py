"""The fourth layer: plots, tables and the Gymnasium bridge, above the methods.
"""
