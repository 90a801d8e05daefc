"""The rule-based finite state machines, written as one-hot CSF tables."""

from __future__ import annotations

import numpy as np

from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES

FSM_VARIANTS = ("W", "D")
FSM_PRIOR = (0.0, 0.0, 1.0)

# next[variant][(previous, linguistic)] — docs/design.md protocol step 9.
_RULES = {
    # DIARC's GH model: the status depends only on the current utterance.
    "W": {(prev, "T"): "I" for prev in COGNITIVE_STATUSES}
    | {(prev, "M"): "A" for prev in COGNITIVE_STATUSES}
    | {(prev, "N"): "F" for prev in COGNITIVE_STATUSES},
    # One-step decay when the object is not mentioned.
    "D": {(prev, "T"): "I" for prev in COGNITIVE_STATUSES}
    | {(prev, "M"): "A" for prev in COGNITIVE_STATUSES}
    | {("I", "N"): "A", ("A", "N"): "F", ("F", "N"): "F"},
}


def fsm_rules(variant: str = "W") -> dict[tuple[str, str], str]:
    """Return the rule table ``{(previous status, linguistic status): next status}``."""
    if variant not in _RULES:
        raise ValueError(f"fsm variant must be one of {FSM_VARIANTS}, not {variant!r}")
    return dict(_RULES[variant])


def fsm_table(variant: str = "W") -> np.ndarray:
    """Return the FSM as a one-hot table ``table[s'][l][s]`` of shape (3, 3, 3)."""
    table = np.zeros((3, 3, 3))
    for (prev, ling), nxt in fsm_rules(variant).items():
        table[
            COGNITIVE_STATUSES.index(prev),
            LINGUISTIC_STATUSES.index(ling),
            COGNITIVE_STATUSES.index(nxt),
        ] = 1.0
    return table
