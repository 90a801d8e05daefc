"""The Cognitive Status Engine a robot runs, its referring forms and the stateless observe()."""

import json

import numpy as np
import pytest

from modeling.engine import CognitiveStatusEngine, CognitiveStatusFilter, fsm_table, observe
from modeling.engine.fsm import FSM_PRIOR


@pytest.fixture
def estimator():
    rng = np.random.default_rng(3)
    table = rng.dirichlet(np.ones(3), size=(3, 3))
    return CognitiveStatusFilter.from_table(table, prior=(0.05, 0.10, 0.85))


def test_engine_matches_one_filter_per_object(estimator):
    engine = CognitiveStatusEngine(estimator, objects=["tube", "box"])
    utterances = [{"tube": "T"}, {"box": "M"}, {}, {"tube": [0.5, 0.5, 0.0], "box": {"T": 1.0}}]
    for utterance in utterances:
        engine.observe(utterance)
    tube = estimator.predict_proba([[0, 0, 1], [1, 0, 0], [1, 0, 0], [0.5, 0.5, 0]])
    box = estimator.predict_proba("NMNT")
    assert engine.beliefs["tube"] == pytest.approx(tube[-1].tolist())
    assert engine.beliefs["box"] == pytest.approx(box[-1].tolist())


def test_objects_mentioned_for_the_first_time_start_at_the_prior(estimator):
    engine = CognitiveStatusEngine(estimator)
    assert engine.status("holder") is None
    assert engine.referring_form("holder") == "the holder"
    engine.observe({"holder": "M"})
    expected = estimator.predict_proba("M")[0]
    assert engine.beliefs["holder"] == pytest.approx(expected.tolist())
    engine.add_object("marker", belief={"I": 0, "A": 0, "F": 1})
    assert engine.status("marker") == "F"


def test_referring_forms_follow_the_givenness_hierarchy():
    engine = CognitiveStatusEngine(
        CognitiveStatusFilter.from_table(fsm_table("W"), prior=FSM_PRIOR)
    )
    engine.observe({"tube": "T", "box": "M"})
    engine.add_object("holder")
    assert [engine.status(o) for o in ("tube", "box", "holder")] == ["I", "A", "F"]
    assert engine.referring_form("tube", "tube") == "it"
    assert engine.referring_form("box") == "that"
    assert engine.referring_form("box", proximal=True) == "this"
    assert engine.referring_form("box", "box") == "this box"
    assert engine.referring_form("holder", "holder") == "that holder"
    assert engine.referring_form("marker", "marker") == "the marker"


def test_stateless_observe_equals_the_engine_and_accepts_model_json(estimator):
    model = json.loads(json.dumps(estimator.to_dict()))
    engine = CognitiveStatusEngine.from_dict(model, objects=["a"])
    beliefs = None
    for utterance in [{"a": "T"}, {"b": "M"}, {}]:
        beliefs = observe(model, beliefs, utterance)
        expected = engine.observe(utterance)
        assert set(beliefs) == set(expected)
        for obj, belief in expected.items():
            assert beliefs[obj] == pytest.approx(belief)
    assert set(beliefs) == {"a", "b"}
    assert observe(estimator, beliefs, {"a": "N"}) == observe(model, beliefs, {"a": "N"})


def test_bad_statuses_are_rejected(estimator):
    engine = CognitiveStatusEngine(estimator)
    with pytest.raises(ValueError):
        engine.observe({"a": "X"})
    with pytest.raises(ValueError):
        engine.observe({"a": [0.5, 0.6, 0.0]})
    with pytest.raises(ValueError):
        engine.observe({"a": {"Q": 1.0}})


def test_adding_objects_in_one_pass_equals_adding_them_one_by_one(estimator):
    rng = np.random.default_rng(5)
    beliefs = {f"o{k}": list(row) for k, row in enumerate(rng.dirichlet(np.ones(3), size=20))}
    beliefs["as-mapping"] = {"I": 0.2, "A": 0.3, "F": 0.5}
    together, one_by_one = CognitiveStatusEngine(estimator), CognitiveStatusEngine(estimator)
    together.add_objects(beliefs)
    for obj, belief in beliefs.items():
        one_by_one.add_object(obj, belief)
    assert together.beliefs == one_by_one.beliefs  # bit for bit
    utterance = {"o3": "T", "o5": [0.0, 0.7, 0.3], "new": "M"}
    assert together.observe(utterance) == one_by_one.observe(utterance)
    assert together.statuses() == {obj: one_by_one.status(obj) for obj in one_by_one.beliefs}
    assert together.referring_forms() == {
        obj: one_by_one.referring_form(obj) for obj in one_by_one.beliefs
    }


def test_adding_objects_raises_for_a_bad_belief_and_adds_none(estimator):
    engine = CognitiveStatusEngine(estimator)
    with pytest.raises(ValueError, match=r"belief must sum to 1, got"):
        engine.add_objects({"a": [0.2, 0.3, 0.5], "b": [0.5, 0.6, 0.0]})
    with pytest.raises(ValueError, match=r"belief must be 3 non-negative numbers, got \[1, 0\]"):
        engine.add_objects({"a": [0.2, 0.3, 0.5], "b": [1, 0]})
    assert engine.beliefs == {}
    assert engine.statuses() == {} and engine.referring_forms() == {}
