"""The CSF estimator, the FSM tables run through it, and row-order invariance of evaluate."""

import itertools
import json

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from modeling.engine import CognitiveStatusFilter, evaluate, fsm_table, simulate_study
from modeling.engine.filter import check_distribution, check_distributions, table_from_counts
from modeling.engine.fsm import FSM_PRIOR, fsm_rules
from modeling.engine.ml import MaximumLikelihoodFilter

STATUSES, LINGUISTIC = "IAF", "NMT"


@pytest.mark.parametrize("variant", ["W", "D"])
def test_fsm_through_the_filter_equals_its_rule_table(variant):
    estimator = CognitiveStatusFilter.from_table(fsm_table(variant), prior=FSM_PRIOR)
    rules = fsm_rules(variant)
    # Every linguistic sequence up to length 4, followed by hand from the rules.
    for length in range(1, 5):
        for sequence in itertools.product(LINGUISTIC, repeat=length):
            state, expected = "F", []
            for ling in sequence:
                state = rules[(state, ling)]
                expected.append(state)
            beliefs = estimator.predict_proba("".join(sequence))
            assert list(estimator.predict("".join(sequence))) == expected
            np.testing.assert_array_equal(beliefs, np.eye(3)[[STATUSES.index(s) for s in expected]])


def test_fsm_rules_as_written_in_design():
    # docs/design.md step 9: W is memoryless T -> I, M -> A, N -> F; D decays I -> A -> F on N.
    assert {fsm_rules("W")[(s, "N")] for s in STATUSES} == {"F"}
    assert [fsm_rules("D")[(s, "N")] for s in STATUSES] == ["A", "F", "F"]
    for variant in "WD":
        assert all(fsm_rules(variant)[(s, "T")] == "I" for s in STATUSES)
        assert all(fsm_rules(variant)[(s, "M")] == "A" for s in STATUSES)
    with pytest.raises(ValueError):
        fsm_table("P2")


def test_table_smoothing_and_empty_rows():
    counts = np.zeros((3, 3, 3))
    counts[0, 0] = [3, 1, 0]
    table = table_from_counts(counts)
    np.testing.assert_allclose(table[0, 0], [0.75, 0.25, 0])
    np.testing.assert_allclose(table[1, 2], [1 / 3] * 3)
    np.testing.assert_allclose(table_from_counts(counts, alpha=1)[0, 0], [4 / 7, 2 / 7, 1 / 7])


def test_fit_predict_and_round_trip():
    rng = np.random.default_rng(0)
    histograms = [rng.integers(0, 5, size=(t, 3, 3)) for t in (2, 4)]
    p_l = [rng.dirichlet(np.ones(3), size=(t, 3)) for t in (2, 4)]
    estimator = CognitiveStatusFilter(alpha=0.5, prior=(0.05, 0.10, 0.85)).fit(histograms, p_l)
    assert estimator.fit(histograms, p_l) is estimator
    assert estimator.table_.shape == estimator.counts_.shape == (3, 3, 3)
    np.testing.assert_allclose(estimator.table_.sum(axis=-1), 1)

    sequence = rng.dirichlet(np.ones(3), size=5)
    beliefs = estimator.predict_proba(sequence)
    assert beliefs.shape == (5, 3)
    np.testing.assert_allclose(beliefs.sum(axis=1), 1)
    batch = estimator.predict_proba(np.stack([sequence, sequence[::-1]], axis=1))
    np.testing.assert_allclose(batch[:, 0], beliefs)

    restored = CognitiveStatusFilter.from_dict(json.loads(json.dumps(estimator.to_dict())))
    np.testing.assert_allclose(restored.predict_proba(sequence), beliefs)
    assert restored.to_dict() == estimator.to_dict()
    with pytest.raises(ValueError):
        CognitiveStatusFilter.from_dict({**estimator.to_dict(), "schema": "other/1"})
    with pytest.raises(NotFittedError):
        CognitiveStatusFilter().predict_proba("NMT")


@pytest.mark.parametrize(
    "estimator",
    [CognitiveStatusFilter(alpha=0.5, prior=(0.2, 0.3, 0.5)), MaximumLikelihoodFilter()],
)
def test_estimators_follow_scikit_learns_contract(estimator):
    """Parameters can be read, set and cloned; unfitted use raises scikit-learn's error."""
    params = estimator.get_params()
    copy = clone(estimator)
    assert copy is not estimator and copy.get_params() == params
    first = next(iter(params))
    assert copy.set_params(**{first: params[first]}) is copy
    with pytest.raises(ValueError, match="Invalid parameter"):
        copy.set_params(no_such_parameter=1)
    # NotFittedError is both a ValueError and an AttributeError, as scikit-learn's callers expect.
    with pytest.raises(ValueError, match="not fitted"):
        clone(estimator).predict_proba("N")
    with pytest.raises(AttributeError, match="not fitted"):
        clone(estimator).predict("N")


def test_predict_ties_go_to_the_first_status():
    uniform = np.full((3, 3, 3), 1 / 3)
    estimator = CognitiveStatusFilter.from_table(uniform)
    assert list(estimator.predict("N")) == ["I"]


def _shuffled(frame, rng):
    return frame.sample(frac=1, random_state=rng.integers(1 << 31)).reset_index(drop=True)


def test_permuting_input_rows_changes_no_output():
    study = simulate_study(seed=5, n_utterances=[4, 3, 5, 2], n_participants=200)
    baseline = json.dumps(evaluate(study.linguistic, study.responses, bootstrap=200).to_dict())
    rng = np.random.default_rng(1)
    for _ in range(3):
        shuffled = evaluate(
            _shuffled(study.linguistic, rng), _shuffled(study.responses, rng), bootstrap=200
        ).to_dict()
        assert json.dumps(shuffled) == baseline


def test_checking_many_distributions_equals_checking_each():
    rows = [*np.random.default_rng(2).dirichlet(np.ones(3), size=50).tolist(), [0, 1, 0]]
    expected = np.array([check_distribution(row, "belief") for row in rows])
    assert np.array_equal(check_distributions(rows, "belief"), expected)  # bit for bit
    assert check_distributions([], "belief").shape == (0, 3)


@pytest.mark.parametrize(
    "bad",
    [[0.5, 0.6, 0.0], [1, 0], [0.5, float("nan"), 0.5], [-0.5, 1.0, 0.5], None, "abc"],
)
def test_checking_many_distributions_raises_the_first_bad_rows_message(bad):
    with pytest.raises(ValueError) as one:
        check_distribution(bad, "belief")
    with pytest.raises(ValueError) as many:
        check_distributions([[0.2, 0.3, 0.5], bad, [1, 1, 1]], "belief")
    assert str(many.value) == str(one.value)
