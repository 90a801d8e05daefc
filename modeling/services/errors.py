"""The error of modeling's writes: what cannot be done, one line per fault."""

from modeling.engine.problems import Problems


class ModelingError(Problems):
    """A run or import that cannot be done; ``problems`` holds one line per fault."""
