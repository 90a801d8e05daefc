"""Writes of modeling, a module per concern; callers import from the concern's module.

``runs`` (model runs), ``plans`` (study plans), ``data`` (a study's engine data sets),
``computations`` (what the two background computations share) and ``errors``.
"""
