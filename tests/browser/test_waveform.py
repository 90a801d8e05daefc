"""The monologue's page in Chromium: words light up while they play; boundaries dragged and keyed."""

import pytest
from playwright.sync_api import expect

from studies.models import Utterance, Word
from tests.browser.axe import violations
from tests.browser.test_monologue_builder import sign_in
from tests.studies.timed_material import TWO_UTTERANCES, timed_monologue

pytestmark = pytest.mark.django_db(transaction=True)

expect.set_options(timeout=20_000)


def word(monologue, utterance, index):
    return Word.objects.get(utterance__monologue=monologue, utterance__order=utterance, index=index)


def spoken(page):
    """Return the words lit up in the page's highlight, as text."""
    return page.evaluate(
        """() => {
          const found = CSS.highlights.get("spoken-word");
          return found ? [...found].map((range) => range.toString()) : [];
        }"""
    )


@pytest.fixture
def timed(db):
    return timed_monologue(TWO_UTTERANCES)


def open_timing(page, monologue):
    sign_in(page)
    page.goto(f"/studies/{monologue.study.slug}/monologues/{monologue.slug}/")
    page.wait_for_selector("[data-waveform][data-drawn]")


@pytest.mark.strict_csp
def test_words_light_up_one_after_another_while_an_utterance_plays(page, timed):
    open_timing(page, timed)
    second = Utterance.objects.get(monologue=timed, order=2)
    text = page.locator(f"[data-utterance-text='{second.pk}']")
    page.get_by_role("button", name="Play 2").click()
    seen = []
    for _ in range(200):
        for lit in spoken(page):
            if lit not in seen:
                seen.append(lit)
        if page.get_by_role("button", name="Play 2").count():
            break  # it stopped by itself at the utterance's end
        page.wait_for_timeout(30)
    assert seen == ["Now", "insert", "it"]
    expect(page.get_by_role("button", name="Play 2")).to_have_attribute("aria-pressed", "false")
    assert spoken(page) == []
    expect(text).not_to_have_attribute("data-speaking", "3")
    # Playback stopped at the utterance's end, not the recording's.
    assert page.evaluate("document.querySelector('[data-recording]').currentTime") < 3.3
    assert violations(page) == []


@pytest.mark.strict_csp
def test_a_boundary_is_dragged_then_keyed_and_saved_as_corrected(page, timed):
    open_timing(page, timed)
    status = page.locator("[data-live-status]")
    handle = page.get_by_role("slider", name="End of “Take”, start of “the”")
    expect(handle).to_have_attribute("aria-valuenow", "0.600")
    box = handle.bounding_box()
    scale = 200  # pixels per second for a recording this short
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 0.1 * scale / 2, y, steps=4)
    page.mouse.move(x + 0.1 * scale, y, steps=4)
    page.mouse.up()
    expect(status).to_have_text("Saved: the end of “Take” at 0.700 s.")
    take, the = word(timed, 1, 1), word(timed, 1, 2)
    assert (take.end_seconds, take.end_corrected) == (0.7, True)
    assert (the.start_seconds, the.start_corrected) == (0.7, True)

    # Utterance 2's start, by keyboard: three steps left, one large one left.
    start = page.get_by_role("slider", name="Start of “Now” (utterance 2 starts)")
    start.focus()
    for key in ("ArrowLeft", "ArrowLeft", "ArrowLeft", "Shift+ArrowLeft"):
        page.keyboard.press(key)
    expect(status).to_have_text("Saved: the start of “Now” at 1.770 s.")
    expect(page.get_by_role("slider", name="Start of “Now” (utterance 2 starts)")).to_be_focused()
    second = Utterance.objects.get(monologue=timed, order=2)
    assert second.start_seconds == 1.77
    expect(page.locator(f"[data-utterance-times='{second.pk}']")).to_have_text("1.770\u20133.000 s")
    # A handle stops at its neighbour: the end of "tube" at 1.300 s.
    start.focus()
    for _ in range(6):
        page.keyboard.press("Shift+ArrowLeft")
    expect(status).to_have_text("Saved: the start of “Now” at 1.300 s.")
    # The words around it play: from the start of "tube" to the end of "Now".
    start = page.get_by_role("slider", name="Start of “Now” (utterance 2 starts)")
    start.focus()
    page.keyboard.press("p")
    page.wait_for_function(
        "() => { const a = document.querySelector('[data-recording]'); return !a.paused; }"
    )
    page.wait_for_function(
        "() => { const a = document.querySelector('[data-recording]'); return a.paused && a.currentTime > 2.1; }"
    )
    assert page.evaluate("document.querySelector('[data-recording]').currentTime") < 2.5
    page.reload()
    page.wait_for_selector("[data-waveform][data-drawn]")
    expect(
        page.get_by_role("slider", name="Start of “Now” (utterance 2 starts)")
    ).to_have_attribute("aria-valuenow", "1.300")
    assert violations(page) == []
