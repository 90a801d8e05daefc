"""The Cognitive Status Engine a robot runs: one filter per familiar object, and referring forms."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .cues import CUE_STATUSES
from .filter import CognitiveStatusFilter, check_distribution, check_distributions
from .multimodal import N_SYMBOLS, joint_observations
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, argmax_first

NOT_MENTIONED = np.array([1.0, 0.0, 0.0])
NO_CUE = np.array([1.0, 0.0, 0.0])

Cue = str | Sequence[float] | Mapping[str, float]


def cue_distribution(value: Cue) -> np.ndarray:
    """Return a cue given as "none"/"gaze"/"gesture", [p_none, p_gaze, p_gesture] or a dict."""
    if isinstance(value, str):
        if value not in CUE_STATUSES:
            raise ValueError(f"cue must be one of {CUE_STATUSES}, not {value!r}")
        return np.eye(3)[CUE_STATUSES.index(value)]
    if isinstance(value, Mapping):
        unknown = set(value) - set(CUE_STATUSES)
        if unknown:
            raise ValueError(f"unknown cue(s) {sorted(unknown)}")
        value = [float(value.get(c, 0.0)) for c in CUE_STATUSES]
    return check_distribution(value, "cue")


def check_table_mm(table: Any) -> np.ndarray:
    """Return a multimodal table (27 x 3 rows or 3 x 9 x 3) as (3, 9, 3), raising ValueError."""
    try:
        array = np.asarray(table, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("table_mm must be 27 rows of 3 probabilities") from None
    if array.size != 3 * N_SYMBOLS * 3 or array.ndim not in (2, 3):
        raise ValueError("table_mm must be 27 rows of 3 probabilities")
    array = array.reshape(3, N_SYMBOLS, 3)
    if not np.isfinite(array).all() or (array < 0).any():
        raise ValueError("table_mm must hold probabilities")
    if not np.allclose(array.sum(axis=-1), 1.0, atol=1e-6):
        raise ValueError("every row of table_mm must sum to 1")
    return array


def with_cues(model: Mapping[str, Any], table_mm: Any) -> dict:
    """Return a model.json dict with the multimodal table of a run with cues (protocol step 23).

    ``table_mm`` (27 x 3, rows (S', L, C) in evaluation.json's order) and ``cue_statuses`` are
    added beside the filter's keys; :meth:`CognitiveStatusFilter.from_dict` ignores them, so the
    file still loads as a plain filter.
    """
    return {
        **dict(model),
        "cue_statuses": list(CUE_STATUSES),
        "table_mm": check_table_mm(table_mm).reshape(3 * N_SYMBOLS, 3).tolist(),
    }


def linguistic_distribution(value: str | Sequence[float] | Mapping[str, float]) -> np.ndarray:
    """Return a status given as "N"/"M"/"T", [pN, pM, pT] or {"N": .., ...} as a vector."""
    if isinstance(value, str):
        if value not in LINGUISTIC_STATUSES:
            raise ValueError(
                f"linguistic status must be one of {LINGUISTIC_STATUSES}, not {value!r}"
            )
        return np.eye(3)[LINGUISTIC_STATUSES.index(value)]
    if isinstance(value, Mapping):
        unknown = set(value) - set(LINGUISTIC_STATUSES)
        if unknown:
            raise ValueError(f"unknown linguistic status(es) {sorted(unknown)}")
        value = [float(value.get(s, 0.0)) for s in LINGUISTIC_STATUSES]
    return check_distribution(value, "linguistic status")


def _belief_values(value: Sequence[float] | Mapping[str, float]) -> Sequence[float]:
    if isinstance(value, Mapping):
        return [float(value.get(s, 0.0)) for s in COGNITIVE_STATUSES]
    return value


def _referring_form(status: str | None, obj: str, noun: str | None, proximal: bool) -> str:
    head = noun if noun is not None else obj
    if status == "I":
        return "it"
    if status == "A":
        if noun is None:
            return "this" if proximal else "that"
        return f"this {noun}"
    if status == "F":
        return f"that {head}"
    return f"the {head}"


class CognitiveStatusEngine:
    """Track the cognitive status of every familiar object through a conversation.

    Each object the engine knows has a belief over (I, A, F), updated by the same fitted
    :class:`CognitiveStatusFilter` after every utterance. Objects without a filter are below
    familiar: the engine licenses only "the N" for them.

    Parameters
    ----------
    estimator : CognitiveStatusFilter
        A fitted filter (table and prior).
    objects : iterable of str, optional
        Objects familiar from the start; they begin at the filter's prior.
    table_mm : array (27, 3) or (3, 9, 3), optional
        The multimodal table of a run with cues; :meth:`observe` then takes a cue per object.
    """

    def __init__(
        self,
        estimator: CognitiveStatusFilter,
        objects: Iterable[str] = (),
        table_mm: Any = None,
    ):
        estimator._check_fitted()
        self.estimator = estimator
        self.table_mm = None if table_mm is None else check_table_mm(table_mm)
        self._beliefs: dict[str, np.ndarray] = {}
        self.add_objects(dict.fromkeys(objects, estimator.prior))

    @classmethod
    def from_dict(
        cls, model: Mapping[str, Any], objects: Iterable[str] = ()
    ) -> CognitiveStatusEngine:
        """Build an engine from a model.json dict (and its ``table_mm``, see :func:`with_cues`)."""
        if model.get("cue_statuses", list(CUE_STATUSES)) != list(CUE_STATUSES):
            raise ValueError(f"cue_statuses must be {list(CUE_STATUSES)}")
        return cls(
            CognitiveStatusFilter.from_dict(dict(model)), objects, table_mm=model.get("table_mm")
        )

    def add_object(
        self, obj: str, belief: Sequence[float] | Mapping[str, float] | None = None
    ) -> None:
        """Start tracking an object that has become familiar, at the prior or a given belief."""
        self.add_objects({obj: self.estimator.prior if belief is None else belief})

    def add_objects(self, beliefs: Mapping[str, Sequence[float] | Mapping[str, float]]) -> None:
        """Start tracking several objects at given beliefs, checked in one pass."""
        rows = [_belief_values(belief) for belief in beliefs.values()]
        vectors = check_distributions(rows, "belief")
        self._beliefs.update(zip(map(str, beliefs), vectors, strict=True))

    def observe(
        self,
        utterance: Mapping[str, str | Sequence[float] | Mapping[str, float]],
        cues: Mapping[str, Cue] | None = None,
    ) -> dict:
        """Update every belief with one utterance and return the new beliefs.

        Parameters
        ----------
        utterance : mapping
            ``{object: status}`` for the objects the utterance refers to, a status being "M"/"T",
            a distribution [pN, pM, pT] or {"N": .., "M": .., "T": ..}. Known objects not listed
            are not mentioned (N); listed objects not yet known become familiar first.
        cues : mapping, optional
            ``{object: cue}`` during the utterance, a cue being "none"/"gaze"/"gesture", a
            distribution [p_none, p_gaze, p_gesture] or a dict of them; objects not listed had
            none. Only for a model fitted with cues (``table_mm``), whose table is then used
            (protocol step 23); cued objects not yet known become familiar first.

        Returns
        -------
        dict
            ``{object: [pI, pA, pF]}`` for every known object.

        Raises
        ------
        ValueError
            For an unknown status or cue, or cues given to a model fitted without them.
        """
        observed = {str(obj): linguistic_distribution(v) for obj, v in utterance.items()}
        if cues is not None and self.table_mm is None:
            raise ValueError("this model was fitted without cues (it has no table_mm)")
        cued = {str(obj): cue_distribution(v) for obj, v in (cues or {}).items()}
        new = (obj for obj in [*observed, *cued] if obj not in self._beliefs)
        self.add_objects(dict.fromkeys(new, self.estimator.prior))
        names = list(self._beliefs)
        if names:
            beliefs = np.stack([self._beliefs[o] for o in names])
            p_l = np.stack([observed.get(o, NOT_MENTIONED) for o in names])
            table = self.estimator.table_
            if self.table_mm is not None:
                # Without a cue every object had none: the nine symbols' (l, none) rows.
                p_c = np.stack([cued.get(o, NO_CUE) for o in names])
                p_l, table = joint_observations(p_l, p_c), self.table_mm
            raw = np.einsum("bi,bl,ils->bs", beliefs, p_l, table)
            updated = raw / raw.sum(axis=1, keepdims=True)
            self._beliefs = dict(zip(names, updated, strict=True))
        return self.beliefs

    @property
    def beliefs(self) -> dict[str, list[float]]:
        """Return ``{object: [pI, pA, pF]}`` for every known object."""
        return {obj: b.tolist() for obj, b in self._beliefs.items()}

    def status(self, obj: str) -> str | None:
        """Return the object's most probable status, or None if it is not familiar."""
        belief = self._beliefs.get(str(obj))
        if belief is None:
            return None
        return COGNITIVE_STATUSES[int(argmax_first(belief))]

    def statuses(self) -> dict[str, str]:
        """Return ``{object: most probable status}`` for every known object, in one pass."""
        index = argmax_first(np.array(list(self._beliefs.values())).reshape(-1, 3))
        return dict(zip(self._beliefs, np.asarray(COGNITIVE_STATUSES)[index].tolist(), strict=True))

    def referring_form(self, obj: str, noun: str | None = None, *, proximal: bool = False) -> str:
        """Return the Givenness Hierarchy form licensed by the object's most probable status.

        In focus -> "it"; activated -> "this"/"that" ("this N" when a noun is given);
        familiar -> "that N"; not tracked -> "the N". ``noun`` defaults to the object id;
        ``proximal`` chooses "this" over "that" for an activated object without a noun.
        """
        return _referring_form(self.status(obj), str(obj), noun, proximal)

    def referring_forms(self) -> dict[str, str]:
        """Return ``{object: referring_form(object)}`` for every known object, in one pass."""
        return {obj: _referring_form(s, obj, None, False) for obj, s in self.statuses().items()}


def observe(
    model: Mapping[str, Any] | CognitiveStatusFilter,
    beliefs: Mapping[str, Sequence[float] | Mapping[str, float]] | None,
    utterance: Mapping[str, str | Sequence[float] | Mapping[str, float]],
    cues: Mapping[str, Cue] | None = None,
) -> dict:
    """Return the beliefs after one utterance, without keeping state between calls.

    Parameters
    ----------
    model : dict or CognitiveStatusFilter
        A fitted filter or its :meth:`CognitiveStatusFilter.to_dict` output.
    beliefs : mapping or None
        ``{object: [pI, pA, pF]}`` before the utterance (None: no object is familiar yet).
    utterance, cues : mapping
        As for :meth:`CognitiveStatusEngine.observe`; cues need a model with ``table_mm``.

    Returns
    -------
    dict
        ``{object: [pI, pA, pF]}`` after the utterance.
    """
    engine = (
        CognitiveStatusEngine(model)
        if isinstance(model, CognitiveStatusFilter)
        else CognitiveStatusEngine.from_dict(model)
    )
    for obj, belief in (beliefs or {}).items():
        engine.add_object(obj, belief)
    return engine.observe(utterance, cues)
