"""The admin refuses, through the same guards, the material edits the builder refuses."""

import pytest
from django.urls import reverse

from annotator.models import Mention
from studies.models import SceneObject, Utterance
from tests.factories import AnnotatorFactory
from tests.studies.builder_material import clean_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study():
    study = clean_study()
    utterance = study.monologues.get(slug="m1").utterances.get(order=1)
    mention = Mention.objects.create(
        annotator=AnnotatorFactory(), utterance=utterance, start=0, end=4, text="Take"
    )
    mention.objects_linked.set([study.scene_objects.get(slug="ball")])
    return study


def object_form(obj: SceneObject, **changes) -> dict:
    data = {
        "study": obj.study_id,
        "slug": obj.slug,
        "label": obj.label,
        "colour": obj.colour,
        "order": obj.order,
        "polygon": str(obj.polygon),
    }
    return {**data, **changes}


def test_the_admin_refuses_a_new_slug_for_an_object_with_mentions(client, researcher, study):
    client.force_login(researcher)
    ball = study.scene_objects.get(slug="ball")
    url = reverse("admin:studies_sceneobject_change", args=[ball.pk])
    response = client.post(url, object_form(ball, slug="red-ball"))
    assert response.status_code == 200
    assert "Object Ball cannot be given another slug: 1 mention links it." in (
        response.content.decode()
    )
    assert SceneObject.objects.get(pk=ball.pk).slug == "ball"
    # A harmless edit of the same object goes through.
    response = client.post(url, object_form(ball, label="Red ball"))
    assert response.status_code == 302
    assert SceneObject.objects.get(pk=ball.pk).label == "Red ball"


def utterance_forms(monologue, texts: dict[int, str]) -> dict:
    utterances = list(monologue.utterances.order_by("order"))
    data = {
        "slug": monologue.slug,
        "title": monologue.title,
        "study": monologue.study_id,
        "order": monologue.order,
        "description": "",
        "utterances-TOTAL_FORMS": len(utterances),
        "utterances-INITIAL_FORMS": len(utterances),
        "utterances-MIN_NUM_FORMS": 0,
        "utterances-MAX_NUM_FORMS": 1000,
    }
    for i, u in enumerate(utterances):
        data |= {
            f"utterances-{i}-id": u.pk,
            f"utterances-{i}-monologue": monologue.pk,
            f"utterances-{i}-order": u.order,
            f"utterances-{i}-text": texts.get(u.order, u.text),
        }
    return data


def test_the_admin_refuses_new_text_for_an_utterance_with_mentions(client, researcher, study):
    client.force_login(researcher)
    monologue = study.monologues.get(slug="m1")
    url = reverse("admin:studies_monologue_change", args=[monologue.pk])
    response = client.post(url, utterance_forms(monologue, {1: "Take the ball."}))
    assert response.status_code == 200
    assert "The text of utterance 1 of Monologue 1 cannot change" in response.content.decode()
    assert Utterance.objects.get(monologue=monologue, order=1).text != "Take the ball."
    response = client.post(url, utterance_forms(monologue, {2: "Then the box."}))
    assert response.status_code == 302
    assert Utterance.objects.get(monologue=monologue, order=2).text == "Then the box."


def test_the_admin_refuses_new_audio_for_an_utterance_participants_heard(client, researcher, study):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from survey.models import Cell, Participant
    from tests.media import wav_silence

    client.force_login(researcher)
    monologue = study.monologues.get(slug="m1")
    cell = Cell.objects.create(study=study, monologue=monologue, prefix=1)
    Participant.objects.create(
        study=study, token="heard-it", platform=Participant.Platform.DIRECT, cell=cell
    )
    url = reverse("admin:studies_monologue_change", args=[monologue.pk])
    data = utterance_forms(monologue, {})
    first, second = (u.audio.name for u in monologue.utterances.order_by("order")[:2])
    response = client.post(
        url, {**data, "utterances-0-audio": SimpleUploadedFile("new.wav", wav_silence(0.5))}
    )
    assert response.status_code == 200
    assert (
        "The audio of utterance 1 of Monologue 1 cannot change: 1 participant heard it"
        in response.content.decode()
    )
    assert Utterance.objects.get(monologue=monologue, order=1).audio.name == first
    # Utterance 2 was not in their prefix: its audio may be set.
    response = client.post(
        url, {**data, "utterances-1-audio": SimpleUploadedFile("two.wav", wav_silence(0.5))}
    )
    assert response.status_code == 302
    assert Utterance.objects.get(monologue=monologue, order=2).audio.name != second
