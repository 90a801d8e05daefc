"""The texts that mean true or false: one definition for the engine's tables and the settings."""

TRUE_TEXTS = frozenset({"true", "1", "yes"})
FALSE_TEXTS = frozenset({"false", "0", "no"})

# A table cell (attention_passed) may hold a number a spreadsheet wrote as a float.
CELL_TRUE_TEXTS = TRUE_TEXTS | {"1.0"}
CELL_FALSE_TEXTS = FALSE_TEXTS | {"0.0"}
# An environment variable may also be a switch.
SWITCH_TRUE_TEXTS = TRUE_TEXTS | {"on"}
SWITCH_FALSE_TEXTS = FALSE_TEXTS | {"off"}
