"""The cue API: shapes, refusals as 400 or 403 with a message, roles and blindness."""

import pytest
from rest_framework.test import APIClient

from annotator.models import AnnotationSettings, Assignment, Cue
from tests.factories import AnnotatorFactory, ResearcherFactory

pytestmark = pytest.mark.django_db


def client_for(user=None):
    client = APIClient()
    if user:
        client.force_login(user)
    return client


def cues_url(data):
    return f"/api/annotator/monologues/{data['monologue'].id}/cues/"


def body(data, **changes):
    return {
        "kind": data["kinds"]["gesture"].id,
        "object": data["tube"].id,
        "start": 0.5,
        "end": 1.0,
        **changes,
    }


def test_create_change_list_undo_and_delete(cue_study):
    client = client_for(AnnotatorFactory())
    created = client.post(cues_url(cue_study), body(cue_study), format="json")
    assert created.status_code == 201, created.content
    cue = created.json()["cue"]
    assert {k: cue[k] for k in ("kind", "object", "start", "end")} == {
        "kind": cue_study["kinds"]["gesture"].id,
        "object": cue_study["tube"].id,
        "start": 0.5,
        "end": 1.0,
    }
    assert created.json()["can_undo"] == 1
    url = f"/api/annotator/cues/{cue['id']}/"
    changed = client.patch(url, {"object": cue_study["box"].id, "end": 1.5}, format="json")
    assert changed.status_code == 200
    assert (changed.json()["cue"]["object"], changed.json()["can_undo"]) == (cue_study["box"].id, 2)
    assert [c["end"] for c in client.get(cues_url(cue_study)).json()] == [1.5]
    state = client.post(f"/api/annotator/monologues/{cue_study['monologue'].id}/undo/").json()
    assert [(c["object"], c["end"]) for c in state["cues"]] == [(cue_study["tube"].id, 1.0)]
    assert client.delete(url).status_code == 204
    assert not Cue.objects.exists()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"start": -1.0}, "A cue cannot start before the recording does (0 s)."),
        ({"start": 1.0, "end": 0.5}, "A cue must end after it starts."),
        ({"end": 9.0}, "The cue ends at 9.000 s, after the recording's end (3.900 s)."),
        ({"kind": 999_999}, "Unknown cue kind for this study."),
        ({"object": 999_999}, "Unknown object for this study."),
    ],
)
def test_refusals_are_400_with_the_message_and_change_nothing(cue_study, changes, message):
    client = client_for(AnnotatorFactory())
    response = client.post(cues_url(cue_study), body(cue_study, **changes), format="json")
    assert response.status_code == 400
    assert response.json()["detail"] == message
    assert not Cue.objects.exists()


@pytest.mark.parametrize(
    "changes", [{"start": "soon"}, {"start": 1e300}, {"kind": 2**63}, {"object": None}, {}]
)
def test_malformed_fields_are_400(cue_study, changes):
    client = client_for(AnnotatorFactory())
    data = body(cue_study, **changes) if changes else {}
    assert client.post(cues_url(cue_study), data, format="json").status_code == 400
    assert not Cue.objects.exists()


def test_cues_are_blind_between_annotators(cue_study):
    owner, other = AnnotatorFactory(), AnnotatorFactory()
    cue = client_for(owner).post(cues_url(cue_study), body(cue_study), format="json").json()["cue"]
    client = client_for(other)
    url = f"/api/annotator/cues/{cue['id']}/"
    assert client.get(cues_url(cue_study)).json() == []
    assert client.patch(url, {"start": 0.1}, format="json").status_code == 404
    assert client.delete(url).status_code == 404
    state = client.get(f"/api/annotator/monologues/{cue_study['monologue'].id}/mentions/").json()
    assert state["cues"] == []
    assert Cue.objects.get().start_seconds == 0.5


def test_researchers_and_anonymous_users_are_refused(cue_study):
    for client in (client_for(ResearcherFactory()), client_for()):
        assert client.get(cues_url(cue_study)).status_code == 403
        assert client.post(cues_url(cue_study), body(cue_study), format="json").status_code == 403
    assert not Cue.objects.exists()


def test_an_unassigned_monologue_is_404_and_a_study_without_cues_403(cue_study):
    annotator = AnnotatorFactory()
    client = client_for(annotator)
    AnnotationSettings.objects.filter(study=cue_study["study"]).update(assignment_mode="explicit")
    assert client.post(cues_url(cue_study), body(cue_study), format="json").status_code == 404
    Assignment.objects.create(annotator=annotator, monologue=cue_study["monologue"])
    AnnotationSettings.objects.filter(study=cue_study["study"]).update(layers="mentions")
    response = client.post(cues_url(cue_study), body(cue_study), format="json")
    assert response.status_code == 403
    assert response.json()["detail"] == "Cues are not annotated in this study."
