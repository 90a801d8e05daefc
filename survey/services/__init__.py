"""Writes of the listening survey, a module per concern; callers import from the concern's module."""
