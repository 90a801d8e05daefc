"""csf_ml's starts (docs/design.md protocol 2, steps 17-18): several, the best kept, recorded."""

import json

import numpy as np
import pytest

from modeling.engine import simulate_study
from modeling.engine.evaluation import evaluate
from modeling.engine.inputs import parse_inputs
from modeling.engine.leave_one_out import leave_one_out_fits
from modeling.engine.ml import SAME_OPTIMUM, MaximumLikelihoodFilter, kept_start
from modeling.engine.results import EvaluationResult
from modeling.engine.simulate import MEMORY_TABLE
from modeling.engine.study import study_arrays


def arrays(study):
    """Return (histograms, p_l, lengths) of a simulated study."""
    parsed = study_arrays(*parse_inputs(study.linguistic, study.responses))
    return parsed.histograms.astype(float), parsed.p_l, parsed.lengths


@pytest.fixture(scope="module")
def small():
    """A study of 3 monologues x 3 objects, 60 participants: its likelihoods have many optima."""
    study = simulate_study(seed=0, n_monologues=3, n_utterances=3, n_objects=3, n_participants=60)
    return arrays(study)


@pytest.fixture(scope="module")
def determined():
    """A noise-free crowd of 2,000 on 4 x 4 sequences: its full-data starts agree (step 17)."""
    study = simulate_study(
        seed=1,
        n_monologues=4,
        n_utterances=4,
        n_objects=4,
        n_participants=2000,
        table=MEMORY_TABLE,
        noise=0.0,
        attention_fail_rate=0.0,
    )
    return arrays(study)


def test_the_first_start_within_the_tolerance_of_the_best_is_kept():
    assert kept_start(np.array([-100.0, -100.0 + 1e-5, -120.0])) == 0
    assert kept_start(np.array([-100.0, -99.0, -99.0 + 1e-5])) == 1
    assert kept_start(np.array([-5.0, -3.0, -1.0])) == 2
    # Below 1 in size the tolerance is absolute.
    assert kept_start(np.array([-0.5, -0.5 + 0.5 * SAME_OPTIMUM])) == 0


def test_the_full_fit_keeps_the_uniform_start_and_its_other_starts_find_better_optima(small):
    histograms, p_l, lengths = small
    uniform = MaximumLikelihoodFilter(random_starts=0).fit(histograms, p_l, lengths)
    several = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    assert len(several.start_objectives_) == 4 and uniform.start_objectives_.shape == (1,)
    assert several.start_objectives_[0] == pytest.approx(uniform.objective_, rel=1e-12)
    # Step 17's fit is the uniform start's, whatever the others found; they tell of better optima.
    np.testing.assert_array_equal(several.table_, uniform.table_)
    assert several.objective_ == several.start_objectives_[0]
    assert several.best_objective_ == several.start_objectives_.max()
    assert several.distinct_optima_ and several.best_objective_ > several.objective_
    again = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    np.testing.assert_array_equal(again.table_, several.table_)
    other = MaximumLikelihoodFilter(random_state=1).fit(histograms, p_l, lengths)
    assert not np.array_equal(other.start_objectives_[1:], several.start_objectives_[1:])
    # A warm start is the one start.
    warm = MaximumLikelihoodFilter().fit(histograms, p_l, lengths, start=several)
    assert warm.start_objectives_.shape == (1,) and warm.best_objective_ == warm.objective_


def test_folds_from_several_starts_are_never_worse_and_often_better(small):
    histograms, p_l, lengths = small
    full = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    warm = leave_one_out_fits(histograms, p_l, lengths, full=full, search="never")
    searched = leave_one_out_fits(histograms, p_l, lengths, full=full, search="always")
    assert not warm.searched and (warm.start == 0).all() and not warm.distinct.any()
    assert searched.searched and searched.summary()["fold_starts"] == 5
    tolerance = SAME_OPTIMUM * np.abs(warm.objective)
    assert (searched.objective >= warm.objective - tolerance).all()
    # On this study several folds end better from another start than the warm one.
    better = searched.objective > warm.objective + tolerance
    assert better.any() and ((searched.start > 0) == better).all()
    np.testing.assert_allclose(searched.gain[better], (searched.objective - warm.objective)[better])
    assert (searched.distinct == (searched.gap > SAME_OPTIMUM * np.abs(searched.objective))).all()
    summary = searched.summary()
    assert summary["distinct_optima"] == int(searched.distinct.sum()) > 0
    assert summary["kept_other_start"] == int(better.sum())
    assert summary["largest_gap"] == pytest.approx(searched.gap.max())
    # Deterministic given the seed.
    again = leave_one_out_fits(histograms, p_l, lengths, full=full, search="always")
    np.testing.assert_array_equal(again.tables, searched.tables)


def test_auto_searches_the_folds_where_the_full_fit_found_distinct_optima(small, determined):
    histograms, p_l, lengths = small
    full = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    assert full.distinct_optima_
    assert leave_one_out_fits(histograms, p_l, lengths, full=full).searched
    histograms, p_l, lengths = determined
    full = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    assert not full.distinct_optima_
    auto = leave_one_out_fits(histograms, p_l, lengths, full=full)
    warm = leave_one_out_fits(histograms, p_l, lengths, full=full, search="never")
    assert not auto.searched and auto.summary()["fold_starts"] == 1
    np.testing.assert_array_equal(auto.tables, warm.tables)
    np.testing.assert_array_equal(auto.objective, warm.objective)
    # The full fit kept the uniform start's optimum, as with one start.
    uniform = MaximumLikelihoodFilter(random_starts=0).fit(histograms, p_l, lengths)
    np.testing.assert_array_equal(full.table_, uniform.table_)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"random_starts": -1}, "random_starts must be a whole number ≥ 0, not -1"),
        ({"random_starts": True}, "random_starts must be a whole number ≥ 0, not True"),
        ({"search": "sometimes"}, "search must be one of auto, always, never, not 'sometimes'"),
    ],
)
def test_bad_fold_start_options_are_refused(small, kwargs, message):
    with pytest.raises(ValueError, match=message):
        leave_one_out_fits(*small, **kwargs)


def test_a_bad_number_of_full_fit_starts_is_refused(small):
    with pytest.raises(ValueError, match="random_starts must be a whole number >= 0, not -2"):
        MaximumLikelihoodFilter(random_starts=-2).fit(*small)


def test_the_evaluation_records_and_reports_the_starts():
    study = simulate_study(seed=0, n_monologues=3, n_utterances=3, n_objects=3, n_participants=60)
    result = evaluate(study.linguistic, study.responses, bootstrap=0, seed=4)
    data = json.loads(json.dumps(result.to_dict()))
    keys = list(data)
    assert keys.index("ml_starts") == keys.index("log_likelihood") + 1
    starts = data["ml_starts"]
    assert starts["seed"] == 4 and starts["full_starts"] == 4 and starts["folds"] == 9
    assert starts["folds_searched"] and starts["fold_starts"] == 5
    assert 0 < starts["distinct_optima"] <= 9 and starts["largest_gap"] > 0
    assert EvaluationResult.from_dict(data).ml_starts == starts
    report = result.summary().as_markdown()
    assert f"in {starts['distinct_optima']} folds the starts reached distinct optima" in report
    assert "csf_ml's fit to all the data started from uniform and 3 random points" in report
    # Without csf_ml there is nothing to record.
    assert (
        "ml_starts"
        not in evaluate(study.linguistic, study.responses, bootstrap=0, ml=False).to_dict()
    )
