"""A participant whose browser cannot load the Ogg original hears the AAC rendition instead."""

import re

import pytest

from studies.monologues import utterance_audio_set
from survey.models import Cell, Event, Participant
from survey.services.cells import cells_sync
from tests.survey.factories import SurveySettingsFactory

pytestmark = pytest.mark.django_db(transaction=True)


def test_listen_falls_back_to_the_rendition_when_the_ogg_fails(page, demo_study):
    page.set_default_timeout(30_000)  # a rendition has just been transcoded on a shared machine
    for utterance in demo_study.monologues.get(slug="m1").utterances.filter(order__lte=2):
        with utterance.audio.open("rb") as stream:
            data = stream.read()
        utterance_audio_set(utterance=utterance, data=data, name="take.ogg")
        assert utterance.audio_universal.name.endswith(".m4a")
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    Cell.objects.filter(study=demo_study).exclude(monologue__slug="m1", prefix=2).update(
        active=False
    )
    # As on Safari: the Ogg original does not load, so the <audio> moves to its next <source>.
    page.route(re.compile(r".*\.ogg(\?.*)?$"), lambda route: route.abort())
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    assert page.locator("[data-problem]").is_hidden()
    participant = Participant.objects.get()
    page.click("[data-continue]")
    page.wait_for_url(re.compile(r"/question/"))
    kinds = list(Event.objects.filter(participant=participant).values_list("kind", "utterance"))
    assert ("ended", 1) in kinds and ("ended", 2) in kinds and ("error", 1) not in kinds
