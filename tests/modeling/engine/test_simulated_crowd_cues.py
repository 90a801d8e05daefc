"""simulate_responses with a cues table: a crowd that reacts to given cues, or ignores them."""

import numpy as np
import pandas as pd
import pytest

from modeling.engine.inputs import InputError
from modeling.engine.simulate import simulate_responses, simulate_study


@pytest.fixture(scope="module")
def study():
    return simulate_study(n_participants=60, seed=3, cues=True)


def test_a_crowd_that_ignores_the_cues_answers_as_one_without_them(study):
    # Strength 0: every cue's row of the table is the linguistic row, so the beliefs and the
    # draws are those of the crowd without cues (same seed).
    plain = simulate_responses(study.linguistic, n_participants=60, seed=5)
    ignoring = simulate_responses(
        study.linguistic, n_participants=60, seed=5, cues=study.cues, cue_strength=0.0
    )
    pd.testing.assert_frame_equal(plain, ignoring)


def test_a_crowd_that_reacts_to_the_cues_answers_otherwise(study):
    plain = simulate_responses(study.linguistic, n_participants=400, seed=5)
    reacting = simulate_responses(
        study.linguistic, n_participants=400, seed=5, cues=study.cues, cue_strength=1.0
    )
    assert len(reacting) == len(plain)
    assert not np.array_equal(plain["q2"].to_numpy(), reacting["q2"].to_numpy())


def test_a_cues_table_of_other_objects_is_refused(study):
    cues = study.cues.assign(object=study.cues["object"].replace({study.cues["object"][0]: "x"}))
    with pytest.raises(InputError, match="unknown object"):
        simulate_responses(study.linguistic, n_participants=10, cues=cues, cue_strength=0.5)
