"""Paired comparison of two models' hits: contingency counts and McNemar tests (step 12)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from statsmodels.stats.contingency_tables import mcnemar


@dataclass(frozen=True)
class Comparison:
    """The 2x2 paired counts of models a and b, with corrected χ², its p and the exact p."""

    a: str
    b: str
    n_ss: int
    n_sf: int
    n_fs: int
    n_ff: int
    chi2: float
    p: float
    p_exact: float
    p_exact_holm: float | None = None

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Comparison:
        """Return the comparison read from a dict of to_dict's."""
        return cls(**data)


def mcnemar_counts(
    n_ss: int, n_sf: int, n_fs: int, n_ff: int, *, a: str = "a", b: str = "b"
) -> Comparison:
    """Return McNemar's continuity-corrected χ² (with its χ²(1) p) and exact two-sided p.

    ``chi2 = (|n_sf - n_fs| - 1)² / (n_sf + n_fs)``, defined as 0 (p = 1) without discordant
    pairs; this is what reproduces Table 4 of Pal et al. (2020) from its Table 2 (the contingency counts).
    """
    table = [[n_ss, n_sf], [n_fs, n_ff]]
    if n_sf + n_fs == 0:
        chi2, p = 0.0, 1.0
    else:
        corrected = mcnemar(table, exact=False, correction=True)
        chi2, p = float(corrected.statistic), float(corrected.pvalue)
        if chi2 == 0.0:
            p = 1.0
    exact = float(mcnemar(table, exact=True).pvalue)
    return Comparison(a, b, int(n_ss), int(n_sf), int(n_fs), int(n_ff), chi2, p, min(exact, 1.0))


def compare(correct_a: np.ndarray, correct_b: np.ndarray, *, a: str, b: str) -> Comparison:
    """Return the McNemar comparison of two boolean hit vectors over the same predictions."""
    hit_a = np.asarray(correct_a, dtype=bool)
    hit_b = np.asarray(correct_b, dtype=bool)
    return mcnemar_counts(
        int((hit_a & hit_b).sum()),
        int((hit_a & ~hit_b).sum()),
        int((~hit_a & hit_b).sum()),
        int((~hit_a & ~hit_b).sum()),
        a=a,
        b=b,
    )


def with_holm(comparisons: list[Comparison]) -> list[Comparison]:
    """Return the comparisons with ``p_exact_holm``, Holm's adjustment over all of them."""
    if not comparisons:
        return []
    adjusted = holm([c.p_exact for c in comparisons])
    return [replace(c, p_exact_holm=float(p)) for c, p in zip(comparisons, adjusted, strict=True)]


def holm(pvalues: list[float]) -> np.ndarray:
    """Return Holm's step-down adjusted p-values, in the input order.

    The same values as ``statsmodels.stats.multitest.multipletests(method="holm")`` (the tests
    check it), which cannot be used here: it calls ``gc.collect()`` on every call, seconds with a
    million-row study in memory.
    """
    p = np.asarray(pvalues, dtype=float)
    order = np.argsort(p, kind="stable")
    stepped = np.maximum.accumulate(p[order] * np.arange(len(p), 0, -1))
    adjusted = np.empty_like(p)
    adjusted[order] = np.minimum(stepped, 1.0)
    return adjusted


def compare_all(hits: dict[str, np.ndarray]) -> list[Comparison]:
    """Compare every pair of models, a before b in the given order, Holm-adjusted."""
    names = list(hits)
    pairs = [
        compare(hits[a], hits[b], a=a, b=b) for i, a in enumerate(names) for b in names[i + 1 :]
    ]
    return with_holm(pairs)
