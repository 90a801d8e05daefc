"""The distractor scenes page: upload through the image checks, preview, remove, protection."""

import html

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse

from studies.models import DistractorScene
from studies.protection import DUPLICATE_HINT
from survey.models import Participant, State
from survey.services.cells import cells_sync
from tests.factories import SVG, MonologueFactory, StudyFactory, UtteranceFactory
from tests.media import raster

pytestmark = pytest.mark.django_db


def _page(study):
    return reverse("study-distractors", args=[study.slug])


def _add(client, study, data, name, label="", **headers):
    return client.post(
        _page(study),
        {"action": "distractor-add", "label": label, "image": SimpleUploadedFile(name, data)},
        **headers,
    )


@pytest.mark.parametrize(
    ("data", "name"),
    [(raster(40, 30), "room.png"), (raster(40, 30, "JPEG"), "room.jpg"), (SVG, "room.svg")],
)
def test_upload_and_preview(client, researcher, data, name):
    study = StudyFactory()
    client.force_login(researcher)
    response = _add(client, study, data, name, follow=True)
    assert "Added distractor scene &#x27;room&#x27;." in response.content.decode()
    distractor = DistractorScene.objects.get(study=study)
    assert (distractor.label, distractor.order) == ("room", 1)
    assert f'<img src="{distractor.image.url}"' in response.content.decode()
    _add(client, study, data, name, label="Second room")
    assert list(study.distractors.values_list("label", "order")) == [
        ("room", 1),
        ("Second room", 2),
    ]


@pytest.mark.parametrize(
    ("data", "name", "message"),
    [
        (b"not a picture", "room.png", "room.png: the file's content is not a PNG image"),
        (raster(4, 4), "room.gif", "room.gif: an image must be one of"),
        (
            b'<svg xmlns="http://www.w3.org/2000/svg" width="4" height="4"><script/></svg>',
            "room.svg",
            "holds a <script> element",
        ),
    ],
)
def test_bad_images_are_refused_and_nothing_is_written(client, researcher, data, name, message):
    study = StudyFactory()
    client.force_login(researcher)
    response = _add(client, study, data, name, follow=True)
    assert message in html.unescape(response.content.decode())
    answer = _add(client, study, data, name, HTTP_ACCEPT="application/json")
    assert answer.status_code == 400 and message in answer.json()["error"]
    assert not DistractorScene.objects.filter(study=study).exists()


def test_an_empty_study_says_the_check_needs_one(client, researcher):
    client.force_login(researcher)
    response = client.get(_page(StudyFactory()))
    assert "The attention check needs at least one distractor scene." in response.content.decode()


def test_remove_deletes_the_row_and_the_file(
    client, researcher, django_capture_on_commit_callbacks
):
    study = StudyFactory()
    client.force_login(researcher)
    _add(client, study, raster(10, 10), "room.png")
    distractor = DistractorScene.objects.get()
    storage, name = distractor.image.storage, distractor.image.name
    with django_capture_on_commit_callbacks(execute=True):
        response = client.post(
            _page(study), {"action": "distractor-remove", "distractor": distractor.pk}, follow=True
        )
    assert "Removed distractor scene" in response.content.decode()
    assert not DistractorScene.objects.exists() and not storage.exists(name)


def _participant(study, cell, token, **fields):
    return Participant.objects.create(
        study=study, token=token, platform="direct", cell=cell, **fields
    )


@pytest.mark.parametrize(
    "fields",
    [
        {"state": State.ATTENTION},
        {"state": State.DEMOGRAPHICS, "attention_passed": False},
        {"state": State.COMPLETED, "attention_passed": True, "completion_code": "GVDONE"},
    ],
)
def test_a_distractor_participants_were_shown_cannot_be_removed(client, researcher, fields):
    study = StudyFactory()
    UtteranceFactory(monologue=MonologueFactory(study=study, order=1), order=1)
    (cell, *_) = cells_sync(study=study)
    client.force_login(researcher)
    _add(client, study, raster(10, 10), "room.png")
    distractor = DistractorScene.objects.get()
    _participant(study, cell, "test-run", state=State.ATTENTION, is_test=True)
    _participant(study, cell, "listening", state=State.LISTEN)
    _participant(study, cell, "shown", **fields)
    answer = client.post(
        _page(study),
        {"action": "distractor-remove", "distractor": distractor.pk},
        HTTP_ACCEPT="application/json",
    )
    assert answer.status_code == 409
    assert answer.json()["problems"] == [
        "The distractor scene 'room' cannot be removed: 1 participant(s) were shown it in the "
        f"attention check, whose answers depend on the pictures shown. {DUPLICATE_HINT}"
    ]
    assert DistractorScene.objects.filter(pk=distractor.pk).exists()
    assert distractor.image.storage.exists(distractor.image.name)


def test_test_runs_and_participants_before_the_check_do_not_block_removal(client, researcher):
    study = StudyFactory()
    UtteranceFactory(monologue=MonologueFactory(study=study, order=1), order=1)
    (cell, *_) = cells_sync(study=study)
    client.force_login(researcher)
    _add(client, study, raster(10, 10), "room.png")
    _participant(study, cell, "test-run", state=State.ATTENTION, is_test=True)
    _participant(study, cell, "listening", state=State.LISTEN)
    distractor = DistractorScene.objects.get()
    client.post(_page(study), {"action": "distractor-remove", "distractor": distractor.pk})
    assert not DistractorScene.objects.exists()
