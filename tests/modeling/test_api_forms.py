"""observe with a run of a study with forms: the form its tree chooses, and the steps since mention."""

import numpy as np
import pytest
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient

from modeling.engine.form_models import predict_tree
from modeling.engine.forms import FORMS
from modeling.models import ModelRun

URL = "/api/engine/observe"


@pytest.fixture
def demo_run(seeded_demo):
    return (
        ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED)
        .order_by("pk")
        .first()
    )


@pytest.fixture
def robot(seeded_demo, researcher):
    client = APIClient()
    client.credentials(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=researcher).key}")
    return client


def _by_hand(tree, beliefs, heard, since_before):
    """Step 25's features at the next step of each object, written out, and the tree's forms."""
    status = {o: int(np.argmax(b)) for o, b in beliefs.items()}
    forms, since = {}, {}
    for obj, belief in beliefs.items():
        letter = heard.get(obj, "N")
        since[obj] = 1 if letter != "N" else min(since_before.get(obj, 5) + 1, 5)
        others = sum(1 for o, s in status.items() if o != obj and s < 2)
        onehot = [float(letter == x) for x in "NMT"]
        row = np.array([*belief, *onehot, since[obj], others], dtype=float)
        forms[obj] = predict_tree(tree, row)
    return forms, since


@pytest.mark.django_db
def test_observe_returns_the_form_the_study_s_tree_chooses(robot, demo_run):
    assert demo_run.form_tree == demo_run.evaluation.referring_forms.tree
    objects = demo_run.object_slugs
    first = robot.post(
        URL, {"run": demo_run.pk, "utterance": {objects[0]: "T"}}, format="json"
    ).json()
    assert set(first["form"]) == set(objects) and set(first["form"].values()) <= set(FORMS)
    forms, since = _by_hand(demo_run.form_tree, first["beliefs"], {objects[0]: "T"}, {})
    assert first["form"] == forms
    assert first["steps_since_mention"] == since
    assert since[objects[0]] == 1 and since[objects[1]] == 5
    second = robot.post(
        URL,
        {
            "run": demo_run.pk,
            "beliefs": first["beliefs"],
            "steps_since_mention": first["steps_since_mention"],
            "utterance": {objects[1]: "M"},
        },
        format="json",
    ).json()
    assert "beliefs" in second, second
    forms, since = _by_hand(
        demo_run.form_tree, second["beliefs"], {objects[1]: "M"}, first["steps_since_mention"]
    )
    assert second["form"] == forms and second["steps_since_mention"] == since
    assert since[objects[0]] == 2 and since[objects[1]] == 1


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("steps", "message"),
    [
        (
            {"OBJ": 0},
            "steps_since_mention['OBJ']: Ensure this value is greater than or equal to 1.",
        ),
        ({"OBJ": 6}, "steps_since_mention['OBJ']: Ensure this value is less than or equal to 5."),
        ({"OBJ": "x"}, "steps_since_mention['OBJ']: A valid integer is required."),
        ({"ghost": 2}, "steps_since_mention: unknown object 'ghost'"),
    ],
)
def test_bad_steps_since_mention_are_400_with_a_message(robot, demo_run, steps, message):
    obj = demo_run.object_slugs[0]
    steps = {obj if k == "OBJ" else k: v for k, v in steps.items()}
    message = message.replace("OBJ", obj)
    response = robot.post(
        URL, {"run": demo_run.pk, "utterance": {}, "steps_since_mention": steps}, format="json"
    )
    assert response.status_code == 400
    assert any(message in problem for problem in response.json()["problems"]), response.json()


@pytest.mark.django_db
def test_a_run_without_forms_returns_no_form(finished_run, researcher):
    client = APIClient()
    client.credentials(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=researcher).key}")
    body = client.post(URL, {"run": finished_run.pk, "utterance": {"o1": "T"}}, format="json")
    assert body.status_code == 200
    assert "form" not in body.json() and "steps_since_mention" not in body.json()


@pytest.mark.django_db
def test_model_json_keeps_the_form_tree(seeded_demo, researcher, demo_run, finished_run):
    from django.test import Client

    from modeling.engine.filter import CognitiveStatusFilter

    client = Client()
    client.force_login(researcher)
    model = client.get(f"/modeling/{seeded_demo.slug}/runs/{demo_run.pk}/model.json").json()
    assert model["form_tree"] == demo_run.form_tree
    assert CognitiveStatusFilter.from_dict(model).table_.tolist() == demo_run.table
    plain = client.get(
        f"/modeling/{finished_run.study.slug}/runs/{finished_run.pk}/model.json"
    ).json()
    assert "form_tree" not in plain
