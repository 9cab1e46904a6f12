"""Foundations that know nothing of optimisation: errors, limits, input checks, files, figures.

Every other layer may import this one; it imports no other part of metaswarm.
"""
