"""observe with cues: a run of a study with cues takes a cue per object, validated and documented."""

import numpy as np
import pytest
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient

from modeling.engine.filter import UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.robot import CognitiveStatusEngine
from modeling.models import ModelRun

URL = "/api/engine/observe"


def a_table_mm(seed: int = 1) -> list[list[float]]:
    """Return a random (27, 3) table with cues, each row a distribution."""
    rows = np.random.default_rng(seed).random((27, 3)) + 0.05
    return (rows / rows.sum(axis=1, keepdims=True)).tolist()


@pytest.fixture
def robot(researcher):
    client = APIClient()
    client.credentials(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=researcher).key}")
    return client


@pytest.fixture
def cue_run(finished_run):
    ModelRun.objects.filter(pk=finished_run.pk).update(table_mm=a_table_mm())
    finished_run.refresh_from_db()
    return finished_run


@pytest.mark.django_db
def test_observe_with_cues_uses_the_runs_table_with_cues(robot, cue_run):
    beliefs = {"o1": [0.2, 0.3, 0.5], "o2": [0.1, 0.1, 0.8], "o3": [0.3, 0.3, 0.4]}
    utterance = {"o1": "T", "o3": [0.0, 0.5, 0.5]}
    cues = {"o2": "gaze", "o3": {"none": 0.5, "gesture": 0.5}}
    response = robot.post(
        URL,
        {"run": cue_run.pk, "beliefs": beliefs, "utterance": utterance, "cues": cues},
        format="json",
    )
    assert response.status_code == 200, response.content
    estimator = CognitiveStatusFilter.from_table(cue_run.table, prior=UNIFORM_PRIOR)
    engine = CognitiveStatusEngine(estimator, table_mm=cue_run.table_mm)
    engine.add_objects(beliefs)
    expected = engine.observe(utterance, cues)
    got = response.json()["beliefs"]
    assert sorted(got) == ["o1", "o2", "o3"]
    for obj, belief in expected.items():
        assert got[obj] == pytest.approx(belief)
    # Without cues the same run answers with its linguistic-only table, as before.
    plain = robot.post(
        URL, {"run": cue_run.pk, "beliefs": beliefs, "utterance": utterance}, format="json"
    ).json()["beliefs"]
    linguistic_only = CognitiveStatusEngine(estimator)
    linguistic_only.add_objects(beliefs)
    for obj, belief in linguistic_only.observe(utterance).items():
        assert plain[obj] == pytest.approx(belief)
    assert plain["o2"] != pytest.approx(got["o2"])


@pytest.mark.django_db
def test_a_gaze_at_an_object_not_tracked_yet_makes_it_familiar_first(robot, cue_run):
    response = robot.post(
        URL,
        {"run": cue_run.pk, "beliefs": {}, "utterance": {}, "cues": {"o4": "gesture"}},
        format="json",
    )
    assert response.status_code == 200, response.content
    assert list(response.json()["beliefs"]) == ["o4"]


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("cues", "message"),
    [
        ({"o1": "points"}, "cues['o1']: cue must be one of ('none', 'gaze', 'gesture')"),
        ({"o1": [0.5, 0.5]}, "cues['o1']: "),
        ({"o1": [0.5, 0.6, 0.0]}, "cues['o1']: "),
        ({"o1": {"stare": 1.0}}, "cues['o1']: unknown cue(s) ['stare']"),
        ({"nothing": "gaze"}, "cues: unknown object 'nothing'"),
        ("gaze", "cues: "),
    ],
)
def test_a_bad_cue_is_400_with_its_message(robot, cue_run, cues, message):
    response = robot.post(
        URL, {"run": cue_run.pk, "utterance": {"o1": "T"}, "cues": cues}, format="json"
    )
    assert response.status_code == 400, response.content
    assert any(p.startswith(message) for p in response.json()["problems"]), response.json()


@pytest.mark.django_db
def test_cues_for_a_run_without_cues_are_refused(robot, finished_run):
    assert finished_run.table_mm is None
    response = robot.post(
        URL, {"run": finished_run.pk, "utterance": {}, "cues": {"o1": "gaze"}}, format="json"
    )
    assert response.status_code == 400
    [problem] = response.json()["problems"]
    assert problem.startswith(f"cues: run {finished_run.pk} was evaluated without cues")


@pytest.mark.django_db
def test_cues_are_in_the_openapi_schema(client, researcher):
    client.force_login(researcher)
    schema = client.get("/api/schema/", HTTP_ACCEPT="application/json").json()
    request = schema["paths"]["/api/engine/observe"]["post"]["requestBody"]
    name = request["content"]["application/json"]["schema"]["$ref"].rsplit("/", 1)[1]
    body = schema["components"]["schemas"][name]
    assert "cues" in body["properties"] and "cues" not in body.get("required", [])
    assert "gesture" in body["properties"]["cues"]["description"]
    assert "With cues" in str(schema)
