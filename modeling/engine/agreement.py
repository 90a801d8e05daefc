"""Inter-annotator agreement on linguistic statuses: Fleiss' kappa and pairwise Cohen's kappa."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import pandas as pd
from statsmodels.stats.inter_rater import cohens_kappa, fleiss_kappa

from .statuses import LINGUISTIC_STATUSES

_ITEM = ["monologue", "utterance", "object"]


@dataclass(frozen=True)
class Agreement:
    """Agreement over the complete utterance x object table (N is a category like the others).

    Kappas are None where undefined (every rating in one category).
    """

    fleiss_kappa: float | None
    per_category: dict[str, float | None]
    per_object: dict[str, float | None]
    pairwise_cohen: list[dict] = field(default_factory=list)
    n_items: int = 0
    n_annotators: int = 0

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {
            "fleiss_kappa": self.fleiss_kappa,
            "per_category": dict(self.per_category),
            "per_object": dict(self.per_object),
            "pairwise_cohen": [dict(p) for p in self.pairwise_cohen],
            "n_items": self.n_items,
            "n_annotators": self.n_annotators,
        }


def _finite(value: float) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def fleiss(table: np.ndarray) -> float | None:
    """Return Fleiss' kappa of an items x categories count table (None if undefined).

    statsmodels computes it when every item has the same number of ratings; with varying numbers
    (some annotators skipped a monologue) the same statistic uses each item's own count
    (Fleiss 1971, eq. 2 with n_i for n), which equals statsmodels' value when counts are equal.
    """
    table = np.asarray(table, dtype=float)
    table = table[table.sum(axis=1) >= 2]
    if table.shape[0] == 0:
        return None
    raters = table.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if np.all(raters == raters[0]):
            return _finite(fleiss_kappa(table, method="fleiss"))
        p_cat = table.sum(axis=0) / table.sum()
        p_item = ((table * (table - 1)).sum(axis=1)) / (raters * (raters - 1))
        expected = (p_cat**2).sum()
        return _finite((p_item.mean() - expected) / (1 - expected))


def agreement(
    labels: pd.DataFrame, *, categories: Sequence[str] = LINGUISTIC_STATUSES
) -> Agreement:
    """Return Fleiss' kappa (overall, per category, per object) and pairwise Cohen's kappa.

    Parameters
    ----------
    labels : DataFrame
        monologue, utterance, object, annotator, status (N/M/T): one row per annotator and
        utterance x object, as :func:`annotator_labels` gives.
    categories : the statuses a label may have, in order (the cue statuses for step 22's).
    """
    categories = list(categories)
    labels = labels[[*_ITEM, "annotator", "status"]].copy()
    for column in ("monologue", "object", "annotator"):
        labels[column] = labels[column].astype(str)
    bad = sorted(set(labels["status"]) - set(categories))
    if bad:
        raise ValueError(f"status must be one of {tuple(categories)}, got {bad}")
    counts = (
        pd.crosstab([labels[c] for c in _ITEM], labels["status"])
        .reindex(columns=categories, fill_value=0)
        .sort_index()
    )
    table = counts.to_numpy(dtype=float)
    raters = table.sum(axis=1, keepdims=True)
    per_category = {
        status: fleiss(np.hstack([table[:, [k]], raters - table[:, [k]]]))
        for k, status in enumerate(categories)
    }
    objects = counts.index.get_level_values("object")
    per_object = {obj: fleiss(table[np.asarray(objects == obj)]) for obj in sorted(set(objects))}

    wide = labels.pivot_table(
        index=_ITEM, columns="annotator", values="status", aggfunc="first"
    ).sort_index()
    pairwise = []
    for a, b in combinations(sorted(wide.columns), 2):
        both = wide[[a, b]].dropna()
        if both.empty:
            continue
        square = (
            pd.crosstab(both[a], both[b])
            .reindex(index=categories, columns=categories)
            .fillna(0)
            .to_numpy()
        )
        with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            kappa = cohens_kappa(square, return_results=False)
        pairwise.append({"a": a, "b": b, "kappa": _finite(kappa), "n_items": len(both)})
    return Agreement(
        fleiss_kappa=fleiss(table),
        per_category=per_category,
        per_object=per_object,
        pairwise_cohen=pairwise,
        n_items=int((raters[:, 0] >= 2).sum()),
        n_annotators=int(labels["annotator"].nunique()),
    )
