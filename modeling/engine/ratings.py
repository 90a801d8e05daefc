"""The naturalness ratings' analysis: mean rating per form source, paired tests over cells.

Input is ratings.csv's table (participant, monologue, prefix, object, model, form, rating):
each participant rated one continuation, whose form came from one source (``model``). A
source's mean is over its participants, with Student's t interval. Sources are compared in
pairs over the cells both were rated in, on the cells' mean ratings: Wilcoxon's signed-rank
test (zero differences dropped, ranks averaged over ties), Holm's adjustment over the pairs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from itertools import combinations

import numpy as np
import pandas as pd
from scipy import stats

from modeling.engine.comparison import holm

RATING_COLUMNS = ("participant", "monologue", "prefix", "object", "model", "form", "rating")
SCALE = (1, 7)
# scipy's choice of method, followed so that the figures are scipy.stats.wilcoxon's (the tests
# check it): exact where it is exact (no ties nor zeros, or few enough signs to enumerate),
# else the normal approximation with the tie correction.
EXACT_MAX_PAIRS = 50
ENUMERATE_MAX_PAIRS = 13


@dataclass(frozen=True)
class SourceRating:
    """One source's ratings: how many, their mean and spread, the mean's 95 % interval."""

    model: str
    n: int
    mean: float
    sd: float | None
    ci95: tuple[float, float] | None
    n_cells: int


@dataclass(frozen=True)
class RatingPair:
    """Sources a and b compared over the cells both were rated in (a's mean minus b's)."""

    a: str
    b: str
    n_cells: int
    n_nonzero: int
    mean_difference: float | None
    statistic: float | None
    p: float | None
    p_holm: float | None


@dataclass(frozen=True)
class RatingAnalysis:
    """The mean rating of every source and the paired test of every pair of sources."""

    models: tuple[str, ...]
    n_participants: int
    n_cells: int
    sources: tuple[SourceRating, ...]
    pairs: tuple[RatingPair, ...]

    def to_dict(self) -> dict:
        """Return the analysis as plain JSON-ready data."""
        return asdict(self)


def mean_interval(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float] | None:
    """Return Student's t interval of the mean of values (None with fewer than two)."""
    n = len(values)
    if n < 2:
        return None
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * np.std(values, ddof=1) / np.sqrt(n)
    mean = float(np.mean(values))
    return (mean - float(half), mean + float(half))


def signed_rank(differences: Sequence[float]) -> tuple[float, float, int]:
    """Return Wilcoxon's two-sided signed-rank test of differences: statistic, p, pairs used.

    The statistic is the smaller of the positive and negative rank sums (scipy's); p is None
    when no difference is non-zero.
    """
    d = np.asarray(differences, dtype=float)
    n_all = len(d)
    nonzero = d[d != 0]
    n = len(nonzero)
    if n == 0:
        return (0.0, float("nan"), 0)
    ranks = stats.rankdata(np.abs(nonzero))
    r_plus = float(ranks[nonzero > 0].sum())
    r_minus = float(ranks[nonzero < 0].sum())
    statistic = min(r_plus, r_minus)
    ties = len(np.unique(ranks)) < n
    if (not ties and n_all == n and n <= EXACT_MAX_PAIRS) or n_all <= ENUMERATE_MAX_PAIRS:
        return (statistic, _exact_p(ranks, r_plus), n)
    _, counts = np.unique(ranks, return_counts=True)
    mean = n * (n + 1) / 4
    variance = (n * (n + 1) * (2 * n + 1) - np.sum(counts**3 - counts) / 2) / 24
    z = (r_plus - mean) / np.sqrt(variance)
    return (statistic, float(min(1.0, 2 * stats.norm.sf(abs(z)))), n)


def _exact_p(ranks: np.ndarray, r_plus: float) -> float:
    """Return the two-sided p of r_plus over every sign of the ranks (ranks are k/2)."""
    doubled = np.rint(ranks * 2).astype(int)
    total = int(doubled.sum())
    # counts[s]: the sign patterns whose positive ranks sum to s/2.
    counts = np.zeros(total + 1)
    counts[0] = 1.0
    for rank in doubled:
        counts[rank:] = counts[rank:] + counts[: total + 1 - rank].copy()
    probability = counts / counts.sum()
    observed = round(r_plus * 2)
    lower = probability[: observed + 1].sum()
    upper = probability[observed:].sum()
    return float(min(1.0, 2 * min(lower, upper)))


def cell_means(ratings: pd.DataFrame) -> pd.DataFrame:
    """Return the mean rating per cell (monologue, prefix) and source: cells x sources."""
    return ratings.pivot_table(
        index=["monologue", "prefix"], columns="model", values="rating", aggfunc="mean"
    )


def ratings_check(ratings: pd.DataFrame) -> list[str]:
    """Return what keeps ratings from being analysed (empty when they can be)."""
    missing = [c for c in RATING_COLUMNS if c not in ratings.columns]
    if missing:
        return [f"ratings: missing columns {', '.join(missing)}"]
    values = pd.to_numeric(ratings["rating"], errors="coerce")
    bad = ratings.index[values.isna() | (values < SCALE[0]) | (values > SCALE[1])]
    return [f"ratings: row {i + 2}: the rating must be 1 to 7" for i in bad[:10]]


def analyse_ratings(
    ratings: pd.DataFrame, *, models: Sequence[str] | None = None
) -> RatingAnalysis:
    """Return the mean rating per source and every pair's signed-rank test over cells.

    models fixes the sources and their order (the study's chosen ones); by default, the
    sources in the table in the order they first appear.
    """
    problems = ratings_check(ratings)
    if problems:
        raise ValueError("; ".join(problems))
    ratings = ratings.assign(rating=ratings["rating"].astype(float))
    order = tuple(models) if models is not None else tuple(dict.fromkeys(ratings["model"]))
    means = cell_means(ratings) if len(ratings) else pd.DataFrame()
    sources = []
    for model in order:
        values = ratings.loc[ratings["model"] == model, "rating"].to_numpy()
        rated = means[model].notna().sum() if model in means.columns else 0
        sources.append(
            SourceRating(
                model=model,
                n=len(values),
                mean=float(values.mean()) if len(values) else float("nan"),
                sd=float(np.std(values, ddof=1)) if len(values) > 1 else None,
                ci95=mean_interval(values),
                n_cells=int(rated),
            )
        )
    pairs = [_pair(means, a, b) for a, b in combinations(order, 2)]
    tested = [i for i, pair in enumerate(pairs) if pair.p is not None]
    adjusted = holm([pairs[i].p for i in tested]) if tested else []
    for i, p_holm in zip(tested, adjusted, strict=True):
        pairs[i] = RatingPair(**{**asdict(pairs[i]), "p_holm": float(p_holm)})
    return RatingAnalysis(
        models=order,
        n_participants=int(ratings["participant"].nunique()),
        n_cells=len(means),
        sources=tuple(sources),
        pairs=tuple(pairs),
    )


def _pair(means: pd.DataFrame, a: str, b: str) -> RatingPair:
    """Return the signed-rank test of a against b over the cells both were rated in."""
    if a not in means.columns or b not in means.columns:
        return RatingPair(a, b, 0, 0, None, None, None, None)
    both = means[[a, b]].dropna()
    differences = (both[a] - both[b]).to_numpy()
    if not len(differences):
        return RatingPair(a, b, 0, 0, None, None, None, None)
    statistic, p, n_nonzero = signed_rank(differences)
    return RatingPair(
        a=a,
        b=b,
        n_cells=len(differences),
        n_nonzero=n_nonzero,
        mean_difference=float(differences.mean()),
        statistic=statistic if n_nonzero else None,
        p=p if n_nonzero else None,
        p_holm=None,
    )
