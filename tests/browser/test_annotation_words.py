"""The annotation page in Chromium: a play button per utterance lights up its words as they play."""

import pytest
from playwright.sync_api import expect

from annotator.models import Mention
from tests.browser.axe import violations
from tests.browser.test_annotator_page import select_text, wait_for_pending
from tests.browser.test_waveform import spoken
from tests.factories import (
    AnnotatorFactory,
    MonologueFactory,
    SceneFactory,
    SceneObjectFactory,
    StudyFactory,
    UtteranceFactory,
)
from tests.studies.timed_material import TWO_UTTERANCES, timed_monologue

pytestmark = pytest.mark.django_db(transaction=True)

expect.set_options(timeout=20_000)


@pytest.fixture
def study(transactional_db):
    study = StudyFactory(slug="timed")
    SceneFactory(study=study)
    SceneObjectFactory(study=study, slug="tube", label="Tube", colour="#1f77b4", order=1)
    timed_monologue(TWO_UTTERANCES, study=study, slug="m1")
    untimed = MonologueFactory(study=study, slug="m2", title="Untimed", order=2)
    UtteranceFactory(monologue=untimed, order=1, text="Put it down.")
    return study


def played_words(page, button):
    """Click the button and collect the words lit up until it stops by itself."""
    button.click()
    expect(button).to_have_attribute("aria-pressed", "true")
    seen = []
    for _ in range(300):
        for lit in spoken(page):
            if lit not in seen:
                seen.append(lit)
        if button.get_attribute("aria-pressed") == "false":
            break
        page.wait_for_timeout(25)
    return seen


def test_words_light_up_on_the_annotation_page_across_its_mentions(page, login, study):
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/timed/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    # A mention first: its underline splits the text into several nodes.
    select_text(page, 1, "the tube")
    wait_for_pending(page)
    page.keyboard.press("1")
    page.wait_for_selector("#save-status[data-state=saved]")
    assert Mention.objects.filter(annotator=user).count() == 1

    first = page.get_by_role("button", name="Play utterance 1")
    assert played_words(page, first) == ["Take", "the", "tube"]
    assert spoken(page) == []
    second = page.get_by_role("button", name="Play utterance 2")
    assert played_words(page, second) == ["Now", "insert", "it"]
    # Playing did not touch the annotation: the mention and its text are as they were.
    expect(page.locator(".utterance-text").first).to_have_text("Take the tube.")
    assert Mention.objects.filter(annotator=user).count() == 1
    assert violations(page) == []


def test_without_timing_there_is_nothing_to_play(page, login, study):
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/timed/m/m2/")
    page.wait_for_selector("#save-status[data-state=saved]")
    expect(page.locator("[data-play-utterance]")).to_have_count(0)
    expect(page.locator("audio")).to_have_count(0)
