"""The suite's memo of evaluations: an equal evaluation is computed once a test session."""

from modeling.engine.io import read_linguistic, read_responses
from tests import conftest


def test_an_equal_evaluation_is_served_from_the_memo_with_its_progress(
    engine_csvs, _memoised_evaluations
):
    from modeling.services import runs

    linguistic_path, responses_path = engine_csvs
    linguistic, responses = read_linguistic(linguistic_path), read_responses(responses_path)
    first, second = [], []
    kept = runs.evaluate(linguistic, responses, bootstrap=200, progress=lambda *s: first.append(s))
    memoised = len(conftest._EVALUATIONS)
    again = runs.evaluate(
        linguistic, responses, bootstrap=200, progress=lambda *s: second.append(s)
    )

    assert len(conftest._EVALUATIONS) == memoised
    assert again.to_dict() == kept.to_dict()
    assert second == first and first
