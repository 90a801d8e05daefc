"""The simulator's data recovers the table it was generated from."""

import numpy as np

from modeling.engine import CognitiveStatusFilter, simulate_responses, simulate_study
from modeling.engine.inputs import parse_inputs
from modeling.engine.study import study_arrays


def _fit(study):
    arrays = study_arrays(*parse_inputs(study.linguistic, study.responses))
    return CognitiveStatusFilter().fit(arrays.histograms, arrays.p_l)


def test_recovers_the_protocols_population_table_at_20000_participants():
    # The pair-count estimator of step 4 converges to expected_table, the same formula applied
    # to the exact cell probabilities; rows need data, so a longer study is simulated.
    study = simulate_study(
        n_monologues=12, n_utterances=5, n_objects=6, n_participants=20_000, seed=2
    )
    estimator = _fit(study)
    populated = estimator.counts_.sum(axis=-1) > 0
    assert populated.sum() >= 8
    assert np.abs(estimator.table_ - study.expected_table)[populated].max() < 0.02


def test_recovers_the_generating_table_when_the_estimator_is_consistent():
    # With exact annotations (one-hot p_L), no answer noise and a table that ignores the previous
    # status, the expected table equals the generating one, so the fit must find it.
    # In-focus mass stays below 1 per utterance (Q1 names one object), so no answer is capped.
    rows = np.array([[0.02, 0.18, 0.8], [0.05, 0.75, 0.2], [0.7, 0.25, 0.05]])
    table = np.broadcast_to(rows, (3, 3, 3)).copy()
    study = simulate_study(
        n_monologues=12,
        n_utterances=5,
        n_objects=6,
        n_participants=20_000,
        table=table,
        noise=0.0,
        annotator_noise=0.0,
        n_annotators=1,
        mention_rate=0.3,
        seed=4,
    )
    np.testing.assert_allclose(study.expected_table, table, atol=1e-12)
    assert np.abs(_fit(study).table_ - table).max() < 0.02


def test_participants_spread_evenly_and_seeded():
    study = simulate_study(seed=0, n_participants=158)
    cells = study.responses.groupby(["monologue", "prefix"]).size()
    assert len(cells) == 16 and cells.max() - cells.min() <= 1
    again = simulate_study(seed=0, n_participants=158)
    assert study.responses.equals(again.responses)
    crowd = simulate_responses(study.linguistic, n_participants=64, seed=1, attention_fail_rate=0)
    assert crowd.groupby(["monologue", "prefix"]).size().eq(4).all()
    assert crowd["attention_passed"].all()
