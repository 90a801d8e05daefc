"""The evaluation's result object: to_dict is evaluation.json, from_dict reads it back."""

import json
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from modeling.engine.evaluation import TrainingSet, evaluate
from modeling.engine.io import write_outputs
from modeling.engine.report import format_accuracy_table, render_markdown
from modeling.engine.results import EvaluationResult
from modeling.engine.simulate import simulate_study


@pytest.fixture(scope="module")
def studies():
    test = simulate_study(seed=2, n_participants=60, n_monologues=2, n_utterances=3, n_objects=3)
    train = simulate_study(seed=5, n_participants=40, n_monologues=2, n_utterances=3, n_objects=4)
    return test, train


def _round_trip(result: EvaluationResult) -> None:
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    again = EvaluationResult.from_dict(data)
    assert again.to_dict() == result.to_dict() == data
    assert EvaluationResult.from_dict(again.to_dict()).to_dict() == data


def test_a_result_with_every_optional_part_round_trips(studies):
    test, train = studies
    training = TrainingSet(train.linguistic, train.responses, name="pilot", fingerprint="f" * 64)
    result = evaluate(test.linguistic, test.responses, bootstrap=20, ml_alpha=0.5, train=[training])
    data = result.to_dict()
    assert {"table_ml", "prior_ml", "log_likelihood"} <= set(data)
    assert data["options"]["train"][0]["name"] == "pilot"
    assert data["bootstrap"]["difference"] and "csf_ml_loo" in data["models"]
    _round_trip(result)


def test_a_result_without_its_optional_parts_round_trips(studies):
    test, _ = studies
    result = evaluate(test.linguistic, test.responses, bootstrap=0, ml=False)
    data = result.to_dict()
    assert "table_ml" not in data and "prior_ml" not in data and "train" not in data["options"]
    assert result.table_ml is None and data["bootstrap"]["difference"] == []
    _round_trip(result)


def test_the_files_written_from_a_result_read_back_are_the_same_bytes(studies, tmp_path):
    test, _ = studies
    result = evaluate(test.linguistic, test.responses, bootstrap=30)
    write_outputs(result, tmp_path / "first")
    text = (tmp_path / "first" / "evaluation.json").read_text(encoding="utf-8")
    write_outputs(EvaluationResult.from_dict(json.loads(text)), tmp_path / "again")
    for path in (tmp_path / "first").iterdir():
        assert (tmp_path / "again" / path.name).read_bytes() == path.read_bytes(), path.name


def test_a_result_is_read_by_attribute_and_cannot_be_changed(studies):
    test, _ = studies
    result = EvaluationResult.from_dict(
        evaluate(test.linguistic, test.responses, bootstrap=0).to_dict()
    )
    assert result.accuracy["fsm"].n == result.n_predictions == len(result.predictions)
    assert result.comparisons[0].a == result.models[0]
    assert result.table.shape == result.table_ml.shape == (3, 3, 3)
    np.testing.assert_allclose(result.table.sum(axis=-1), 1.0)
    with pytest.raises(FrozenInstanceError):
        result.models = ()
    with pytest.raises(ValueError, match="read-only"):
        result.table[0, 0, 0] = 0.5


def test_another_schema_is_refused():
    with pytest.raises(ValueError, match=r"schema 'givenness\.plan/1' is not"):
        EvaluationResult.from_dict({"schema": "givenness.plan/1"})


def test_summary_gives_the_cli_table_the_markdown_report_and_its_html(studies):
    test, _ = studies
    evaluation = evaluate(test.linguistic, test.responses, bootstrap=0)
    summary = evaluation.summary(target_per_cell=40)
    assert summary.as_text() == format_accuracy_table(evaluation) == str(summary)
    assert summary.as_markdown() == render_markdown(evaluation, 40)
    html = summary.as_html()
    assert html.startswith("<h1>Cognitive status model evaluation</h1>")
    assert "<table>" in html and "<th>Model</th>" in html
    assert summary._repr_html_() == html
