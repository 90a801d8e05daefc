"""The set-up page's layers and cue kinds: saved by researchers, bad input changes nothing."""

import pytest
from django.contrib.auth.models import User
from django.test import Client

from annotator import selectors
from annotator.models import CueKind

MANAGE = "/annotate/ofai-tube/manage/"


@pytest.fixture
def researcher(annotated_demo):
    client = Client()
    client.force_login(User.objects.get(username="researcher"))
    return client


def settings_of(study):
    study.refresh_from_db()
    return selectors.annotation_settings_for(study=study)


def test_the_page_shows_the_layers_and_the_kinds(researcher):
    page = researcher.get(MANAGE).content.decode()
    assert "Layers and cues" in page
    assert "Mentions and cues" in page
    assert "<td>gaze</td><td>Gaze</td>" in page and "<td>gesture</td><td>Gesture</td>" in page


def test_layers_and_chosen_cue_annotators_are_saved(researcher, annotated_demo):
    a2 = User.objects.get(username="annotator2")
    response = researcher.post(
        MANAGE + "layers/",
        {"layers": "both", "cue_annotators_mode": "chosen", "cue_annotators": [a2.id]},
        follow=True,
    )
    assert "Annotation layers saved." in response.content.decode()
    found = settings_of(annotated_demo)
    assert (found.layers, found.cue_annotators_mode) == ("both", "chosen")
    assert list(found.cue_annotators.all()) == [a2]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"layers": "video", "cue_annotators_mode": "assigned"}, "Select a valid choice."),
        (
            {"layers": "cues", "cue_annotators_mode": "chosen"},
            "Choose at least one cue annotator, or let every annotator mark cues.",
        ),
        (
            {"layers": "cues", "cue_annotators_mode": "assigned", "cue_annotators": ["999999"]},
            "999999 is not an annotator.",
        ),
    ],
)
def test_bad_layers_are_refused_with_a_message(researcher, annotated_demo, data, message):
    response = researcher.post(MANAGE + "layers/", data, follow=True)
    assert message in response.content.decode()
    assert settings_of(annotated_demo).layers == "mentions"


def test_a_kind_is_added_refused_twice_and_removed(researcher, annotated_demo):
    response = researcher.post(
        MANAGE + "cue-kinds/", {"name": "Holds up", "counts_as": "gesture"}, follow=True
    )
    assert "Cue kind added." in response.content.decode()
    kind = CueKind.objects.get(study=annotated_demo, name="holds up")
    assert kind.counts_as == "gesture"
    response = researcher.post(
        MANAGE + "cue-kinds/", {"name": "holds up", "counts_as": "gaze"}, follow=True
    )
    assert "The study already has the cue kind &#x27;holds up&#x27;." in response.content.decode()
    response = researcher.post(
        MANAGE + "cue-kinds/", {"name": "x" * 41, "counts_as": "gaze"}, follow=True
    )
    assert "at most 40 characters" in response.content.decode()
    response = researcher.post(
        MANAGE + "cue-kinds/", {"name": "nods", "counts_as": "smile"}, follow=True
    )
    assert "Select a valid choice." in response.content.decode()
    gaze = CueKind.objects.get(study=annotated_demo, name="gaze")
    response = researcher.post(MANAGE + "cue-kinds/remove/", {"kind": gaze.id}, follow=True)
    assert "Every study has the cue kind" in response.content.decode()
    response = researcher.post(MANAGE + "cue-kinds/remove/", {"kind": kind.id}, follow=True)
    assert "Cue kind “holds up” removed." in response.content.decode()
    assert list(CueKind.objects.filter(study=annotated_demo).values_list("name", flat=True)) == [
        "gaze",
        "gesture",
    ]


def test_an_annotator_cannot_change_the_layers(annotated_demo):
    client = Client()
    client.force_login(User.objects.get(username="annotator1"))
    response = client.post(
        MANAGE + "layers/", {"layers": "cues", "cue_annotators_mode": "assigned"}
    )
    assert response.status_code == 403
    assert settings_of(annotated_demo).layers == "mentions"
