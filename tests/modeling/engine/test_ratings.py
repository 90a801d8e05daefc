"""The ratings' analysis: means with t intervals, Wilcoxon signed-rank over cells, Holm; the plan."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from statsmodels.stats.multitest import multipletests

from modeling.engine.plan import plan_rating_power, rating_plan_problems
from modeling.engine.ratings import analyse_ratings, mean_interval, signed_rank


@pytest.mark.parametrize("kind", ["continuous", "halves", "tenths"])
@pytest.mark.parametrize("seed", range(40))
def test_the_signed_rank_test_is_scipys(kind, seed):
    # Continuous differences take scipy's exact path; halves and tenths (cell means of 1-7
    # ratings) have ties and zeros, the permutation (n <= 13) or the normal path (n > 13).
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 70))
    d = {
        "continuous": rng.normal(0.3, 1, n),
        "halves": rng.integers(-3, 4, n) / 2,
        "tenths": np.round(rng.normal(0.4, 1, n), 1),
    }[kind]
    if not np.any(d != 0):
        d[0] = 0.5
    statistic, p, used = signed_rank(d)
    expected = stats.wilcoxon(d)
    assert statistic == pytest.approx(expected.statistic)
    assert p == pytest.approx(expected.pvalue, rel=1e-9, abs=1e-12)
    assert used == np.count_nonzero(d)


def test_the_signed_rank_test_by_hand():
    # d = 1, 2, 3, -4: ranks 1..4, W+ = 6, W- = 4. Of the 16 sign patterns, 7 have a positive
    # rank sum of at least 6 (their negative ones {}, {1}, {2}, {3}, {4}, {1,2}, {1,3} sum to
    # at most 4), fewer than those with at most 6: p = 2 * 7/16 = 0.875.
    assert signed_rank([1, 2, 3, -4]) == (4.0, 0.875, 4)
    # Zeros are dropped (Wilcoxon's rule); nothing left to test gives no p.
    statistic, p, used = signed_rank([0, 0])
    assert (statistic, used) == (0.0, 0) and np.isnan(p)


def ratings_table(rows):
    return pd.DataFrame(
        [
            {
                "participant": f"P{i}",
                "monologue": m,
                "prefix": k,
                "object": "tube-1",
                "model": model,
                "form": "it",
                "rating": r,
            }
            for i, (m, k, model, r) in enumerate(rows)
        ]
    )


def test_means_intervals_and_holm_over_the_pairs():
    rng = np.random.default_rng(5)
    rows = []
    centre = {"rfs_tree": 4.0, "rfs_indefinite": 5.0, "human": 5.5}
    for m in ("m1", "m2", "m3"):
        for k in range(1, 6):
            for model, mean in centre.items():
                for _ in range(2):
                    rating = int(np.clip(np.rint(rng.normal(mean, 1.2)), 1, 7))
                    rows.append((m, k, model, rating))
    table = ratings_table(rows)
    analysis = analyse_ratings(table, models=["rfs_tree", "rfs_indefinite", "human"])
    assert analysis.n_participants == len(rows) and analysis.n_cells == 15
    for source in analysis.sources:
        values = table.loc[table["model"] == source.model, "rating"].to_numpy(float)
        low, high = stats.t.interval(0.95, len(values) - 1, values.mean(), stats.sem(values))
        assert source.mean == pytest.approx(values.mean())
        assert source.ci95 == pytest.approx((low, high))
        assert (source.n, source.n_cells) == (30, 15)
    means = table.pivot_table(index=["monologue", "prefix"], columns="model", values="rating")
    p = []
    for pair in analysis.pairs:
        d = (means[pair.a] - means[pair.b]).to_numpy()
        expected = stats.wilcoxon(d)
        assert pair.p == pytest.approx(expected.pvalue)
        assert pair.statistic == pytest.approx(expected.statistic)
        assert pair.mean_difference == pytest.approx(d.mean())
        p.append(pair.p)
    assert [pair.p_holm for pair in analysis.pairs] == pytest.approx(
        list(multipletests(p, method="holm")[1])
    )
    assert [(pair.a, pair.b) for pair in analysis.pairs] == [
        ("rfs_tree", "rfs_indefinite"),
        ("rfs_tree", "human"),
        ("rfs_indefinite", "human"),
    ]


def test_pairs_use_only_the_cells_both_sources_were_rated_in():
    rows = [
        ("m1", 1, "a", 3),
        ("m1", 1, "b", 5),
        ("m1", 2, "a", 4),
        ("m1", 2, "b", 6),
        ("m1", 3, "a", 2),  # b never rated here (the speaker's form was missing)
        ("m1", 4, "a", 2),
        ("m1", 4, "b", 2),  # a zero difference: dropped by the test
    ]
    analysis = analyse_ratings(ratings_table(rows), models=["a", "b", "c"])
    ab, ac, bc = analysis.pairs
    assert (ab.n_cells, ab.n_nonzero) == (3, 2)
    assert ab.mean_difference == pytest.approx(-4 / 3)
    assert ab.p == pytest.approx(stats.wilcoxon([-2, -2, 0]).pvalue)
    assert ab.p_holm == pytest.approx(ab.p)  # the only pair tested
    assert ac.p is None and bc.p_holm is None
    assert analysis.sources[2].n == 0 and analysis.sources[2].ci95 is None


def test_bad_ratings_are_refused():
    table = ratings_table([("m1", 1, "a", 8), ("m1", 1, "b", "x")])
    with pytest.raises(ValueError, match="row 2: the rating must be 1 to 7; ratings: row 3"):
        analyse_ratings(table)
    with pytest.raises(ValueError, match="missing columns form"):
        analyse_ratings(table.drop(columns="form"))


def test_a_single_rating_has_no_interval():
    assert mean_interval(np.array([4.0])) is None


def test_the_rating_plan_gains_power_with_participants_and_is_reproducible():
    means = {"rfs_tree": 4.0, "rfs_indefinite": 5.0}
    plan = plan_rating_power(means, sd=1.5, n_cells=16, grid=(2, 8, 32), replicates=60, seed=1)
    powers = [p.power["rfs_tree vs rfs_indefinite"] for p in plan.points]
    assert powers == sorted(powers) and powers[-1] > 0.9 and powers[0] < 0.5
    again = plan_rating_power(means, sd=1.5, n_cells=16, grid=(2, 8, 32), replicates=60, seed=1)
    assert again == plan
    assert plan.answer.startswith("About ")
    assert "(alpha = 0.05)" in plan.answer  # one pair: no Holm family to name
    assert plan.points[1].participants == 8 * 16


def test_without_a_difference_the_rating_plan_rejects_at_most_about_alpha():
    means = {"a": 4.0, "b": 4.0, "c": 4.0}
    plan = plan_rating_power(means, sd=1.5, n_cells=20, grid=(12,), replicates=200, seed=2)
    # Holm over three pairs keeps every pair's rejections near or under alpha = 0.05.
    assert all(p <= 0.08 for p in plan.points[0].power.values())
    assert plan.answer.startswith("Not reached within 12 per cell")
    assert "(Holm over 3 pairs, alpha = 0.05)" in plan.answer


def test_rating_plan_parameters_are_checked():
    problems = rating_plan_problems(
        means={"a": 8.0},
        sd=0,
        cell_sd=-1,
        n_cells=1,
        grid=[0],
        replicates=0,
        pair=["a", "a"],
        significance=1.5,
        power=0,
    )
    assert problems == [
        "the pilot needs the mean rating of at least two sources",
        "the mean rating of a must be within 1-7, not 8.0",
        "the spread of the ratings must be above 0 and at most 6, not 0",
        "the spread between cells must be 0 to 6, not -1",
        "the number of cells must be 2 to 1000, not 1",
        "participants per cell must be 1 to 10000",
        "replicates must be 1 to 10000, not 0",
        "the pair must be two different sources of the pilot",
        "the significance level must be between 0 and 1, not 1.5",
        "the target power must be between 0 and 1, not 0",
    ]
    with pytest.raises(ValueError, match="the pair must be two different sources"):
        plan_rating_power({"a": 4.0, "b": 5.0}, sd=1.0, n_cells=4, pair=("a", "z"))
