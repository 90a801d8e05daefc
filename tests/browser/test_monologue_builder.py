"""The monologues page in Chromium: transcript, reorder by drag and keyboard, upload, record."""

import re
import time

import pytest
from playwright.sync_api import expect

from studies.bundles import study_import
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import Monologue, Study, Utterance
from studies.monologues import monologues_from_transcript
from tests.browser.routes import FirstRequestHeld
from tests.factories import ResearcherFactory, StudyFactory
from tests.media import wav_silence

pytestmark = pytest.mark.django_db(transaction=True)

TRANSCRIPT = "# First\nOne.\nTwo.\nThree.\n\n# Second\nAlpha.\nBeta.\n"


# The shared machine can be slow: the pages wait for the server's answers, not for a clock.
expect.set_options(timeout=20_000)


def sign_in(page):
    page.set_default_timeout(30_000)
    ResearcherFactory(username="builder")
    page.goto("/accounts/login/")
    page.fill("#id_username", "builder")
    page.fill("#id_password", "pw-for-tests")
    page.click("button[type=submit]")
    page.wait_for_url(lambda url: "/accounts/login/" not in url)


def built_study():
    study = StudyFactory(slug="built")
    monologues_from_transcript(study=study, text=TRANSCRIPT)
    return study


def texts(study, slug):
    monologue = Monologue.objects.get(study=study, slug=slug)
    return list(monologue.utterances.order_by("order").values_list("text", flat=True))


def item(page, selector):
    return page.locator(f"li[data-item]{selector}")


@pytest.mark.strict_csp
def test_paste_preview_and_add_a_transcript(page):
    study = StudyFactory(slug="fresh")
    sign_in(page)
    page.goto("/studies/fresh/monologues/")
    page.fill("#transcript-text", TRANSCRIPT + "\n" + "x" * 700)
    page.get_by_role("button", name="Preview").click()
    expect(page.locator("[data-transcript-problems]")).to_contain_text(
        "line 10: longer than 600 characters"
    )
    page.fill("#transcript-text", TRANSCRIPT)
    page.get_by_role("button", name="Preview").click()
    expect(page.locator("[data-transcript-preview]")).to_contain_text("Preview: 2 monologues")
    assert not Monologue.objects.filter(study=study).exists()
    page.click("[data-transcript-create]")
    expect(page.locator(".messages")).to_contain_text("Added 2 monologue(s) with 5 utterance(s).")
    expect(page.locator("[data-utterance]")).to_have_count(5)
    assert texts(study, "m2") == ["Alpha.", "Beta."]


@pytest.mark.strict_csp
def test_drag_reorders_utterances_and_monologues_on_the_server(page):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    status = page.locator("[data-live-status]")
    handle = item(page, "[data-utterance='m1-3']").locator("[data-drag-handle]")
    handle.drag_to(item(page, "[data-utterance='m1-1']"), target_position={"x": 40, "y": 4})
    expect(status).to_have_text("Moved to position 1 of 3.")
    assert texts(study, "m1") == ["Three.", "One.", "Two."]
    # The page renumbers: the moved row is now m1-1.
    expect(item(page, "[data-utterance='m1-1']").locator("[data-text]")).to_have_value("Three.")

    second = item(page, "[data-monologue='m2']")
    second.locator("[data-drag-handle]").first.drag_to(
        item(page, "[data-monologue='m1']"), target_position={"x": 40, "y": 4}
    )
    expect(status).to_have_text("Moved to position 1 of 2.")
    assert list(study.monologues.values_list("slug", flat=True)) == ["m2", "m1"]
    page.reload()
    expect(page.locator("li[data-monologue]").first).to_have_attribute("data-monologue", "m2")


@pytest.mark.strict_csp
def test_keyboard_moves_keep_the_focus_and_are_saved(page):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    status = page.locator("[data-live-status]")
    three = Utterance.objects.get(monologue__study=study, text="Three.").pk
    one = Utterance.objects.get(monologue__study=study, text="One.").pk
    # Rows are found by id: their data-utterance names follow their positions.
    field = page.locator(f"#text-{three}")
    field.focus()
    page.keyboard.press("Alt+ArrowUp")
    expect(status).to_have_text("Moved to position 2 of 3.")
    page.keyboard.press("Alt+ArrowUp")
    expect(status).to_have_text("Moved to position 1 of 3.")
    expect(field).to_be_focused()
    assert texts(study, "m1") == ["Three.", "One.", "Two."]
    # At the top, Alt+Up does nothing and the up button is disabled.
    expect(item(page, "[data-utterance='m1-1']").get_by_label("Move utterance up")).to_be_disabled()

    down = item(page, f"[data-item='{one}']").get_by_label("Move utterance down")
    down.click()
    expect(status).to_have_text("Moved to position 3 of 3.")
    # At the bottom its down button is disabled, so its up button keeps the focus.
    expect(down).to_be_disabled()
    expect(item(page, f"[data-item='{one}']").get_by_label("Move utterance up")).to_be_focused()
    up = item(page, f"[data-item='{three}']").get_by_label("Move utterance down")
    up.focus()
    page.keyboard.press("Enter")
    expect(status).to_have_text("Moved to position 2 of 3.")
    expect(up).to_be_focused()
    assert texts(study, "m1") == ["Two.", "Three.", "One."]


def test_a_move_made_while_the_last_is_answered_leaves_after_it(page):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    three = Utterance.objects.get(monologue__study=study, text="Three.").pk
    move = FirstRequestHeld(
        page,
        "**/studies/built/monologues/",
        lambda request: request.method == "POST" and "utterance-move" in request.post_data,
    )
    page.locator(f"#text-{three}").focus()
    page.keyboard.press("Alt+ArrowUp")
    move.wait()
    page.keyboard.press("Alt+ArrowUp")
    page.wait_for_timeout(300)
    assert len(move.sent) == 1, "a second move left before the first was answered"

    move.release()
    expect(page.locator("[data-live-status]")).to_have_text("Moved to position 1 of 3.")
    assert len(move.sent) == 2
    assert texts(study, "m1") == ["Three.", "One.", "Two."]
    expect(page.locator("li[data-item] [data-text]").first).to_have_value("Three.")


def test_a_refused_move_shows_why_and_restores_the_order(page, monkeypatch):
    from studies import protection

    def guard(*, study, change, target):
        return ["Participants heard this monologue. Duplicate the study."]

    monkeypatch.setattr(protection, "_guards", [guard])
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    item(page, "[data-utterance='m1-2']").locator("[data-text]").focus()
    page.keyboard.press("Alt+ArrowDown")
    expect(page.locator("[data-page-error]")).to_have_text(
        "Participants heard this monologue. Duplicate the study."
    )
    expect(item(page, "[data-utterance='m1-2']").locator("[data-text]")).to_have_value("Two.")
    assert texts(study, "m1") == ["One.", "Two.", "Three."]


def test_upload_audio_for_an_utterance_and_play_it_in_place(page, tmp_path):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    row = item(page, "[data-utterance='m2-1']")
    clip = tmp_path / "alpha.wav"
    clip.write_bytes(wav_silence(1.25))
    row.locator("[data-audio-file]").set_input_files(str(clip))
    row.locator("[data-audio-upload]").click()
    expect(page.locator(".messages")).to_contain_text("Audio of utterance 1 saved: 1.25 s.")
    row = item(page, "[data-utterance='m2-1']")
    expect(row.locator("[data-duration]")).to_have_text("1.25 s")
    player = row.locator("audio[data-audio]")
    expect(player).to_have_count(1)
    # Played, the browser loads the stored file and agrees on its length.
    player.evaluate("el => el.play()")
    page.wait_for_function(
        "el => el.readyState >= 1 && Math.abs(el.duration - 1.25) < 0.05",
        arg=player.element_handle(),
    )
    assert Utterance.objects.get(monologue__study=study, monologue__slug="m2", order=1).audio


def test_the_demo_monologues_page_loads_an_utterance_audio_only_when_it_is_played(page):
    study_import(directory=DEMO_BUNDLE, status=Study.DRAFT)
    sign_in(page)
    fetched = []
    page.on("request", lambda r: r.url.endswith(".ogg") and fetched.append(r.url.rsplit("/")[-1]))
    page.goto("/studies/ofai-tube/monologues/")
    players = page.locator("audio[data-audio]")
    expect(players).to_have_count(16)
    page.wait_for_load_state("networkidle")
    # Sixteen players each asking for their file's metadata made the page's load seconds long.
    assert fetched == []
    player = item(page, "[data-utterance='m2-3']").locator("audio[data-audio]")
    player.evaluate("el => el.play()")
    page.wait_for_function("el => el.readyState >= 1", arg=player.element_handle())
    assert set(fetched) == {"m2-3.ogg"}


@pytest.mark.strict_csp
def test_record_play_back_record_again_and_keep(recording_page):
    page = recording_page
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    page.evaluate("window.notReloaded = true")
    row = item(page, "[data-utterance='m1-2']")
    recorder = row.locator("[data-recorder]")
    expect(recorder).to_be_visible()
    recorder.get_by_role("button", name="Record").click()
    expect(recorder.locator("[data-record-status]")).to_contain_text("Recording")
    page.wait_for_timeout(700)
    recorder.get_by_role("button", name="Stop").click()
    take = recorder.locator("[data-take]")
    expect(take).to_be_visible()
    expect(take).to_have_attribute("src", re.compile(r"^blob:"))
    # The page's policy lets the take load from its blob: URL (the player can play it back).
    deadline = time.monotonic() + 20
    while take.evaluate("el => el.readyState") < 1 and time.monotonic() < deadline:
        page.wait_for_timeout(100)
    assert take.evaluate("el => el.readyState") >= 1
    assert take.evaluate("el => el.error") is None
    # Record again replaces the take; only the kept one is sent.
    recorder.get_by_role("button", name="Record again").click()
    page.wait_for_timeout(1500)
    recorder.get_by_role("button", name="Stop").click()
    expect(recorder.get_by_role("button", name="Keep")).to_be_visible()
    recorder.get_by_role("button", name="Keep").click()
    page.wait_for_load_state("load")
    row = item(page, "[data-utterance='m1-2']")
    expect(row.locator("[data-duration]")).to_have_text(re.compile(r"^1\.[4-9]\d s$"))
    # Kept without a reload: the row shows the stored take at once.
    assert page.evaluate("window.notReloaded") is True
    utterance = Utterance.objects.get(monologue__study=study, monologue__slug="m1", order=2)
    # Chromium records MP4 (Opus) when asked for audio/mp4, the first type the page tries.
    assert utterance.audio.name.endswith(("m1-2.m4a", "m1-2.webm"))
