"""A participant sees the scene and hears the monologue kept in an S3 bucket (MEDIA_STORAGE=s3)."""

import re

import pytest

from studies.bundles import study_import
from studies.management.commands.seed_demo import DEMO_BUNDLE
from survey.models import Cell, Event, Participant
from survey.services.cells import cells_sync
from tests.s3 import bucket_keys, media_bucket
from tests.survey.factories import SurveySettingsFactory

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture
def bucket(settings):
    with media_bucket(settings) as s3:
        yield s3


def test_a_participant_sees_and_hears_the_study_from_the_bucket(page, bucket):
    study = study_import(directory=DEMO_BUNDLE, status="live")
    assert study.scene.image.name in bucket_keys(bucket)
    SurveySettingsFactory(study=study, memorise_seconds=1)
    cells_sync(study=study)
    Cell.objects.filter(study=study).exclude(monologue__slug="m1", prefix=2).update(active=False)
    page.goto(f"/s/{study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    # The scene came from the bucket through the app: a picture the browser could decode.
    scene = page.locator("img").first
    scene.wait_for()
    assert scene.evaluate("img => img.complete && img.naturalWidth > 0")
    # Its address is the app's own, never the bucket's (the token in it is random letters,
    # so the test is on where the address points, not on what it spells).
    assert scene.get_attribute("src").startswith(f"/s/{study.slug}/p/")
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
