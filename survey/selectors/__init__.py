"""Reads of the listening survey, a module per concern; callers import from the concern's module.

``settings`` (a study's survey set-up), ``participants``, ``steps`` (a participant's steps),
``dashboard`` (the researcher's dashboard and the cells) and ``exports`` (the three exports).
"""
