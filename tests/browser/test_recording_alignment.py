"""A monologue's recording in Chromium: upload, a word without a pronunciation, the lexicon,
alignment, the timing download and the recording playing in place."""

import pytest
from playwright.sync_api import expect

from studies.models import LexiconEntry, Monologue, Recording, Word
from studies.monologues import monologues_from_transcript
from tests.browser.axe import violations
from tests.browser.test_monologue_builder import sign_in
from tests.factories import StudyFactory
from tests.speech import spoken_monologue

pytestmark = pytest.mark.django_db(transaction=True)

TEXTS = ["Take the zorbly tube with your right hand.", "Put it on the box."]

expect.set_options(timeout=20_000)


def fits(page):
    """Check the page fits a laptop's screen and a phone's without sideways scrolling."""
    for width, height in ((1366, 768), (390, 844)):
        page.set_viewport_size({"width": width, "height": height})
        assert page.evaluate("() => document.documentElement.scrollWidth") <= width
    page.set_viewport_size({"width": 1366, "height": 768})


@pytest.mark.strict_csp
def test_upload_a_recording_add_a_pronunciation_and_download_its_timing(page, tmp_path):
    study = StudyFactory(slug="recorded")
    monologues_from_transcript(study=study, text="# Take\n" + "\n".join(TEXTS) + "\n")
    take, _ = spoken_monologue(TEXTS, tmp_path / "take.wav")
    sign_in(page)
    page.goto("/studies/recorded/monologues/")
    form = page.locator("[data-recording='m1'] [data-recording-form]")
    form.locator("input[type=file]").set_input_files(str(take))
    form.get_by_role("button", name="Upload recording").click()
    expect(page.locator(".messages")).to_contain_text(
        "could not be aligned: no pronunciation for zorbly"
    )
    expect(page.locator("[data-alignment-status='failed']")).to_contain_text("Not aligned")

    page.get_by_role("link", name="lexicon").click()
    missing = page.locator("[data-lexicon-missing='zorbly']")
    suggestion = missing.locator("input[name=pronunciation]")
    expect(suggestion).to_have_value("Z OW1 R B L IY0")  # espeak-ng's phonemes in ARPAbet
    assert violations(page) == []
    suggestion.fill("Z OR B L IY")
    missing.get_by_role("button", name="Save").click()
    expect(page.locator(".messages")).to_contain_text("Not ARPAbet phones of the model: OR")
    assert not LexiconEntry.objects.exists()
    page.locator("[data-lexicon-missing='zorbly'] input[name=pronunciation]").fill(
        "Z AO1 R B L IY0"
    )
    page.locator("[data-lexicon-missing='zorbly']").get_by_role("button", name="Save").click()
    expect(page.locator(".messages")).to_contain_text("Saved: zorbly is said Z AO1 R B L IY0.")
    expect(page.locator("[data-lexicon-entry='zorbly']")).to_have_count(1)
    fits(page)

    page.goto("/studies/recorded/monologues/")
    status = page.locator("[data-recording='m1'] [data-alignment-status]")
    expect(status).to_contain_text("Aligned 13 of 13 words timed (Forced alignment)")
    assert violations(page, "[data-recording='m1']") == []
    monologue = Monologue.objects.get(study=study)
    assert not Word.objects.filter(utterance__monologue=monologue, start_seconds=None).exists()

    with page.expect_download() as download:
        page.locator("[data-recording='m1']").get_by_role("link", name="TextGrid").click()
    grid = download.value.path().read_text()
    assert '"words"' in grid and '"zorbly"' in grid and '"Put it on the box."' in grid

    fits(page)

    # The recording plays in place; the browser agrees on its length.
    player = page.locator("[data-recording='m1'] [data-recording-player]")
    player.evaluate("el => el.play()")
    recording = Recording.objects.get(monologue=monologue)
    page.wait_for_function(
        "([el, seconds]) => el.readyState >= 1 && Math.abs(el.duration - seconds) < 0.05",
        arg=[player.element_handle(), recording.duration_seconds],
    )
