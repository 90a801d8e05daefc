"""McNemar, Clopper-Pearson, Holm and the kappas cross-checked on many random tables."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest
from scipy.stats import chi2 as chi2_distribution
from statsmodels.stats.contingency_tables import mcnemar
from statsmodels.stats.inter_rater import aggregate_raters, cohens_kappa, fleiss_kappa
from statsmodels.stats.multitest import multipletests

from modeling.engine.agreement import agreement, fleiss
from modeling.engine.comparison import compare_all, mcnemar_counts, with_holm
from modeling.engine.metrics import accuracy

RNG_SEEDS = range(40)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_mcnemar_matches_statsmodels_and_the_design_formula(seed):
    rng = np.random.default_rng(seed)
    n_ss, n_sf, n_fs, n_ff = (int(x) for x in rng.integers(0, 60, size=4))
    result = mcnemar_counts(n_ss, n_sf, n_fs, n_ff)
    table = [[n_ss, n_sf], [n_fs, n_ff]]
    discordant = n_sf + n_fs
    if discordant:
        corrected = mcnemar(table, exact=False, correction=True)
        assert result.chi2 == pytest.approx(corrected.statistic, rel=1e-12)
        # docs/design.md step 12, written out independently of statsmodels.
        assert result.chi2 == pytest.approx((abs(n_sf - n_fs) - 1) ** 2 / discordant, rel=1e-12)
        expected_p = chi2_distribution.sf(result.chi2, 1) if result.chi2 > 0 else 1.0
        assert result.p == pytest.approx(expected_p, rel=1e-9)
        assert result.p_exact == pytest.approx(binomtest(n_sf, discordant).pvalue, rel=1e-9)
    else:
        assert (result.chi2, result.p, result.p_exact) == (0.0, 1.0, 1.0)
    assert result.p_exact == pytest.approx(mcnemar(table, exact=True).pvalue, rel=1e-12)


def test_mcnemar_without_discordant_pairs_is_zero_with_p_one():
    result = mcnemar_counts(10, 0, 0, 5)
    assert (result.chi2, result.p, result.p_exact) == (0.0, 1.0, 1.0)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_holm_matches_statsmodels(seed):
    rng = np.random.default_rng(seed)
    hits = {f"m{k}": rng.random(50) < rng.uniform(0.2, 0.9) for k in range(4)}
    comparisons = compare_all(hits)
    assert len(comparisons) == 6
    expected = multipletests([c.p_exact for c in comparisons], method="holm")[1]
    assert [c.p_exact_holm for c in comparisons] == pytest.approx(expected.tolist())
    assert with_holm([]) == []


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_clopper_pearson_matches_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200))
    hits = rng.random(n) < rng.uniform(0, 1)
    result = accuracy(hits)
    interval = binomtest(int(hits.sum()), n).proportion_ci(0.95, method="exact")
    assert result.ci95 == pytest.approx((interval.low, interval.high), abs=1e-9)
    assert result.accuracy == hits.mean()


def test_accuracy_boundaries_are_closed():
    assert accuracy(np.ones(10, bool)).ci95[1] == 1.0
    assert accuracy(np.zeros(10, bool)).ci95[0] == 0.0
    assert accuracy(np.zeros(0, bool)).accuracy is None


def _random_labels(rng, n_items, n_raters):
    statuses = np.array(["N", "M", "T"])
    rows = []
    for item in range(n_items):
        base = rng.integers(0, 3)
        for rater in range(n_raters):
            status = base if rng.random() < 0.6 else rng.integers(0, 3)
            rows.append(("m1", item + 1, f"o{item % 3}", f"a{rater}", statuses[status]))
    return pd.DataFrame(rows, columns=["monologue", "utterance", "object", "annotator", "status"])


def _fleiss_by_formula(table):
    """Fleiss (1971): kappa = (P_bar - P_e) / (1 - P_e), equal raters per item."""
    table = np.asarray(table, float)
    n = table.sum(axis=1)[0]
    p_j = table.sum(axis=0) / table.sum()
    p_i = ((table**2).sum(axis=1) - n) / (n * (n - 1))
    return (p_i.mean() - (p_j**2).sum()) / (1 - (p_j**2).sum())


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_kappas_match_statsmodels(seed):
    rng = np.random.default_rng(seed)
    n_raters = int(rng.integers(2, 6))
    labels = _random_labels(rng, int(rng.integers(5, 40)), n_raters)
    result = agreement(labels)

    wide = labels.pivot_table(
        index=["monologue", "utterance", "object"],
        columns="annotator",
        values="status",
        aggfunc="first",
    )
    codes = wide.replace({"N": 0, "M": 1, "T": 2}).to_numpy(dtype=int)
    table, _ = aggregate_raters(codes, n_cat=3)
    assert result.fleiss_kappa == pytest.approx(fleiss_kappa(table), rel=1e-9, abs=1e-12)
    assert result.fleiss_kappa == pytest.approx(_fleiss_by_formula(table), rel=1e-9, abs=1e-12)
    # Per-category kappa (Fleiss 1971, eq. 12) computed from the formula directly.
    n = n_raters
    for k, status in enumerate("NMT"):
        p = table[:, k].sum() / table.sum()
        if 0 < p < 1:
            expected = 1 - (table[:, k] * (n - table[:, k])).sum() / (
                len(table) * n * (n - 1) * p * (1 - p)
            )
            assert result.per_category[status] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    for pair in result.pairwise_cohen:
        a = wide[pair["a"]].map({"N": 0, "M": 1, "T": 2}).to_numpy()
        b = wide[pair["b"]].map({"N": 0, "M": 1, "T": 2}).to_numpy()
        square = np.zeros((3, 3))
        np.add.at(square, (a, b), 1)
        p_o = np.trace(square) / square.sum()
        p_e = (square.sum(0) * square.sum(1)).sum() / square.sum() ** 2
        if p_e < 1:
            assert pair["kappa"] == pytest.approx(cohens_kappa(square).kappa, rel=1e-9)
            assert pair["kappa"] == pytest.approx((p_o - p_e) / (1 - p_e), rel=1e-9)


def test_fleiss_with_varying_raters_equals_statsmodels_when_counts_are_equal():
    rng = np.random.default_rng(7)
    table = np.stack([rng.multinomial(4, [0.5, 0.3, 0.2]) for _ in range(30)])
    assert fleiss(table) == pytest.approx(fleiss_kappa(table), rel=1e-12)
    uneven = np.vstack([table, [[2, 1, 0]]])
    value = fleiss(uneven)
    assert value is not None and -1 <= value <= 1


def test_undefined_kappa_is_none():
    labels = pd.DataFrame(
        [("m1", 1, "o1", a, "N") for a in ("a1", "a2")] + [("m1", 2, "o1", a, "N") for a in "xy"],
        columns=["monologue", "utterance", "object", "annotator", "status"],
    )
    result = agreement(labels)
    assert result.fleiss_kappa is None
    assert result.to_dict()["fleiss_kappa"] is None
