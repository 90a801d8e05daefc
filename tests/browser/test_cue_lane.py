"""The annotation page's cue lane in Chromium: a gesture marked by keyboard, snapping, undo."""

import pytest
from playwright.sync_api import expect

from annotator.cues import cue_kind_add
from annotator.models import AnnotationSettings, Cue
from tests.browser.axe import violations
from tests.factories import AnnotatorFactory, SceneFactory, SceneObjectFactory, StudyFactory
from tests.studies.timed_material import TWO_UTTERANCES, timed_monologue

pytestmark = pytest.mark.django_db(transaction=True)

expect.set_options(timeout=20_000)


@pytest.fixture
def study(transactional_db):
    """Return a study of both layers whose one monologue's words are timed.

    Its word boundaries are 0.3, 0.6, 0.8, 1.3 (utterance 1) and 1.9, 2.2, 2.7, 2.75, 3.0
    (utterance 2); the recording lasts 3.5 s.
    """
    study = StudyFactory(slug="cued")
    SceneFactory(study=study)
    SceneObjectFactory(study=study, slug="tube", label="Tube", colour="#1f77b4", order=1)
    SceneObjectFactory(study=study, slug="box", label="Box", colour="#d62728", order=2)
    AnnotationSettings.objects.create(study=study, layers="both")
    timed_monologue(TWO_UTTERANCES, study=study, slug="m1")
    return study


def playhead(page) -> float:
    return float(page.locator("#cue-playhead").get_attribute("data-time"))


def saved(page):
    page.wait_for_selector("#save-status[data-state=saved]")


def test_a_gesture_marked_by_keyboard_snaps_to_words_unless_alt_is_held(page, login, study):
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/cued/m/m1/")
    saved(page)
    track = page.locator("#cue-track")
    track.focus()
    keys = page.keyboard
    # To the start of "the" (0.6 s), then 0.05 s on: "[" snaps back to 0.6.
    keys.press("ArrowRight")
    keys.press("ArrowRight")
    keys.press("Shift+ArrowRight")
    assert playhead(page) == pytest.approx(0.65)
    keys.press("BracketLeft")
    # On to 1.35 s, just after "tube" ends: "]" snaps to its end, 1.3.
    keys.press("ArrowRight")
    keys.press("ArrowRight")
    keys.press("Shift+ArrowRight")
    keys.press("BracketRight")
    expect(page.locator("#cue-status")).to_contain_text("0.60 s to 1.30 s")
    keys.press("h")
    keys.press("1")
    saved(page)
    cue = Cue.objects.get(source__annotator=user)
    assert (cue.kind.name, cue.scene_object.slug) == ("gesture", "tube")
    assert (cue.start_seconds, cue.end_seconds) == (0.6, 1.3)
    expect(page.get_by_role("button", name="gesture at Tube, 0.60 s to 1.30 s")).to_be_visible()
    expect(page.locator("#cue-status")).to_contain_text("Stored: gesture at Tube")

    # With Alt held the edges stay where the playhead is: 1.35 to 2.25, a gaze at the box.
    # The stored cue is not selected, so [ starts the next one.
    expect(page.locator(".cue[aria-pressed=true]")).to_have_count(0)
    keys.press("Alt+BracketLeft")
    keys.press("ArrowRight")
    keys.press("ArrowRight")
    keys.press("Shift+ArrowRight")
    keys.press("Alt+BracketRight")
    keys.press("g")
    keys.press("2")
    saved(page)
    gaze = Cue.objects.get(source__annotator=user, kind__name="gaze")
    assert (gaze.scene_object.slug, gaze.start_seconds, gaze.end_seconds) == ("box", 1.35, 2.25)
    expect(page.locator(".cue")).to_have_count(2)

    # Undo takes the gaze back; a reload keeps the gesture.
    keys.press("Control+z")
    saved(page)
    expect(page.locator(".cue")).to_have_count(1)
    assert Cue.objects.filter(source__annotator=user).count() == 1
    page.reload()
    saved(page)
    expect(page.locator(".cue")).to_have_count(1)
    expect(page.get_by_role("button", name="gesture at Tube, 0.60 s to 1.30 s")).to_be_visible()
    assert violations(page) == []


def test_a_selected_cue_is_relinked_and_deleted_by_keyboard(page, login, study):
    cue_kind_add(study=study, name="holds up", counts_as="gesture")
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/cued/m/m1/")
    saved(page)
    # The study's own kind has the first free letter of its name (h is gesture's).
    expect(page.locator("[data-cue-kind]").nth(2)).to_have_text("O holds up")
    page.locator("#cue-track").focus()
    keys = page.keyboard
    keys.press("ArrowRight")
    keys.press("BracketLeft")
    keys.press("ArrowRight")
    keys.press("BracketRight")
    keys.press("o")
    keys.press("1")
    saved(page)
    cue = Cue.objects.get()
    assert (cue.kind.name, cue.start_seconds, cue.end_seconds) == ("holds up", 0.3, 0.6)
    assert cue.kind.counts_as == "gesture"
    keys.press("Tab")  # to the cue: it is selected
    expect(page.locator(".cue[aria-pressed=true]")).to_have_count(1)
    keys.press("2")
    saved(page)
    cue.refresh_from_db()
    assert cue.scene_object.slug == "box"
    page.locator(".cue").focus()
    keys.press("Delete")
    saved(page)
    assert not Cue.objects.exists()
    expect(page.locator(".cue")).to_have_count(0)
