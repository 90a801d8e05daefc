"""A study built from an empty database through the pages alone, launched and taken part in.

With SCREENSHOTS=1 the run also writes docs/studies.md's walk-through pictures to docs/screenshots/.
"""

import io
import os
import re
import time
import zipfile
from pathlib import Path

import pytest
from PIL import Image, ImageDraw
from playwright.sync_api import expect

from studies.bundles import study_to_dict
from studies.models import SceneObject, Study, Utterance
from survey.models import Participant, State
from tests.browser.contexts import browser_context
from tests.browser.test_survey_flow import the_scene
from tests.browser.test_touch_targets import PHONE, question_url, tap_every_hotspot
from tests.factories import ResearcherFactory
from tests.media import wav_silence

pytestmark = pytest.mark.django_db(transaction=True)

SLUG = "shelf"
TRANSCRIPT = "# Breakfast\nPick up the cup.\nPut it next to the lamp.\n\n# Tidy up\nOpen the box.\nPut that in it.\n"
SCREENSHOTS = Path(__file__).resolve().parents[2] / "docs" / "screenshots"
VIEWPORT = {"width": 1280, "height": 800}


def scene_png(path: Path) -> Path:
    """Draw a small table-top scene (a cup, a lamp, a box) as an 800 x 500 PNG."""
    image = Image.new("RGB", (800, 500), "#f3efe6")
    draw = ImageDraw.Draw(image)
    draw.rectangle([0, 380, 800, 500], fill="#c8a878")  # the table
    draw.polygon([(120, 260), (220, 260), (205, 380), (135, 380)], fill="#d9534f")  # cup
    draw.rectangle([360, 140, 470, 380], fill="#f0c040")  # lamp
    draw.rectangle([560, 250, 720, 380], fill="#5b8bd0")  # box
    image.save(path)
    return path


def shot(page, name: str, tmp_path: Path) -> None:
    folder = SCREENSHOTS if os.environ.get("SCREENSHOTS") else tmp_path
    folder.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(folder / f"{name}.png"))


def at(page, x: float, y: float) -> tuple[float, float]:
    box = page.get_by_test_id("editor-canvas").bounding_box()
    return box["x"] + x * box["width"], box["y"] + y * box["height"]


def wait_for_polygon(slug: str, check, timeout: float = 15.0) -> list:
    deadline = time.monotonic() + timeout
    while True:
        obj = SceneObject.objects.filter(study__slug=SLUG, slug=slug).first()
        if obj is not None and check(obj.polygon):
            return obj.polygon
        assert time.monotonic() < deadline, f"{slug} is stored as {obj and obj.polygon}"
        time.sleep(0.1)


def near(polygon, expected, tolerance=0.01) -> bool:
    return len(polygon) == len(expected) and all(
        abs(a - b) <= tolerance
        for p, q in zip(polygon, expected, strict=True)
        for a, b in zip(p, q, strict=True)
    )


def findings(page) -> list[str]:
    return [text.strip() for text in page.locator(".readiness .finding").all_inner_texts()]


@pytest.fixture
def builder(recording_browser, live_server):
    """A researcher's browser: 1280 x 800, with Chromium's fake microphone allowed."""
    with browser_context(
        recording_browser,
        timeout_ms=30_000,
        base_url=live_server.url,
        viewport=VIEWPORT,
        permissions=["microphone"],
        bypass_csp=True,
    ) as context:
        yield context.new_page()


@pytest.fixture
def participant_page(recording_browser, live_server):
    """A participant's browser, a context of its own (no cookie of the researcher's)."""
    # One Playwright per process: every context of this test comes from the same Chromium.
    with browser_context(
        recording_browser,
        timeout_ms=30_000,
        base_url=live_server.url,
        viewport=VIEWPORT,
        bypass_csp=True,
    ) as context:
        yield context.new_page()


@pytest.fixture
def phone(recording_browser, live_server):
    with browser_context(
        recording_browser,
        timeout_ms=30_000,
        base_url=live_server.url,
        viewport=PHONE,
        has_touch=True,
        is_mobile=True,
        bypass_csp=True,
    ) as context:
        yield context.new_page()


def build_the_study(page, tmp_path: Path) -> None:
    """From the home page to a launched study, through the builder's pages only."""
    ResearcherFactory(username="builder")
    page.goto("/accounts/login/")
    page.fill("#id_username", "builder")
    page.fill("#id_password", "pw-for-tests")
    page.click("button[type=submit]")
    page.wait_for_url(lambda url: "/accounts/login/" not in url)

    # 1. New study: slug, title and guidelines, previewed as annotators will read them.
    page.get_by_role("link", name="New study").click()
    # The preview follows what is typed once its script has run: typing sooner shows nothing.
    page.wait_for_url("**/studies/new/")
    page.wait_for_load_state()
    page.fill("#id_slug", SLUG)
    page.fill("#id_title", "Cups, lamps and boxes")
    page.fill("#id_description", "Which object does a listener take 'it' and 'that' to mean?")
    page.fill(
        "#id_guidelines",
        "## What to underline\n\n- every phrase that refers to an object: *the cup*, **it**\n"
        "- mark the sentence's topic",
    )
    preview = page.locator("[data-preview-for=id_guidelines]")
    expect(preview.locator("h4")).to_have_text("What to underline")
    expect(preview.locator("strong")).to_have_text("it")
    shot(page, "1-new-study", tmp_path)
    page.get_by_role("button", name="Create the study").click()
    page.wait_for_url(f"**/studies/{SLUG}/")
    assert Study.objects.get(slug=SLUG).status == Study.DRAFT
    assert "Error The study has no scene picture." in findings(page)

    # 2. The scene.
    page.get_by_role("link", name="Scene picture", exact=True).click()
    page.get_by_test_id("scene-file").set_input_files(str(scene_png(tmp_path / "table.png")))
    page.get_by_test_id("scene-upload").click()
    expect(page.get_by_test_id("scene-size")).to_contain_text("800 \u00d7 500 px")

    # 3. Three objects, their hotspots drawn on the picture.
    page.goto(f"/studies/{SLUG}/objects/")
    for slug, label in (("cup", "Cup"), ("lamp", "Lamp"), ("box", "Box")):
        page.get_by_test_id("new-slug").fill(slug)
        page.get_by_test_id("new-label").fill(label)
        page.get_by_test_id("new-object").click()
        expect(page.get_by_test_id(f"object-{slug}")).to_be_visible()
    page.get_by_test_id("editor-canvas").wait_for()
    # The cup: a polygon by clicks, closed on its first vertex.
    page.get_by_test_id("select-object-cup").click()
    page.get_by_test_id("mode-polygon").click()
    cup = [[0.15, 0.52], [0.275, 0.52], [0.256, 0.76], [0.169, 0.76]]
    for x, y in cup:
        page.mouse.click(*at(page, x, y))
    page.get_by_test_id("first-vertex").click()
    wait_for_polygon("cup", lambda p: near(p, cup))
    # The lamp: a rectangle by drag.
    page.get_by_test_id("select-object-lamp").click()
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(*at(page, 0.45, 0.28))
    page.mouse.down()
    page.mouse.move(*at(page, 0.52, 0.5), steps=4)
    page.mouse.move(*at(page, 0.5875, 0.76), steps=4)
    page.mouse.up()
    lamp = [[0.45, 0.28], [0.5875, 0.28], [0.5875, 0.76], [0.45, 0.76]]
    wait_for_polygon("lamp", lambda p: near(p, lamp))
    # The box: a rectangle first, then one vertex dragged to where the box really is.
    page.get_by_test_id("select-object-box").click()
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(*at(page, 0.72, 0.5))
    page.mouse.down()
    page.mouse.move(*at(page, 0.8, 0.6), steps=4)
    page.mouse.move(*at(page, 0.9, 0.76), steps=4)
    page.mouse.up()
    wait_for_polygon("box", lambda p: len(p) == 4)
    page.get_by_test_id("mode-select").click()
    page.mouse.move(*at(page, 0.72, 0.5))
    page.mouse.down()
    page.mouse.move(*at(page, 0.71, 0.5), steps=3)
    page.mouse.move(*at(page, 0.70, 0.5), steps=3)
    page.mouse.up()
    box = [[0.70, 0.5], [0.9, 0.5], [0.9, 0.76], [0.72, 0.76]]
    wait_for_polygon("box", lambda p: near(p, box))
    expect(page.get_by_test_id("save-status")).to_have_attribute("data-state", "saved")
    shot(page, "2-hotspots", tmp_path)

    # 4. Two monologues pasted as one transcript.
    page.goto(f"/studies/{SLUG}/monologues/")
    page.fill("#transcript-text", TRANSCRIPT)
    page.get_by_role("button", name="Preview").click()
    expect(page.locator("[data-transcript-preview]")).to_contain_text("Preview: 2 monologues")
    page.click("[data-transcript-create]")
    expect(page.locator("[data-utterance]")).to_have_count(4)

    # 5. Audio: three uploads and one recording from the (fake) microphone.
    for name, seconds in (("m1-1", 1.0), ("m1-2", 1.2), ("m2-1", 0.8)):
        order = name.split("-")[1]
        clip = tmp_path / f"{name}.wav"
        clip.write_bytes(wav_silence(seconds))
        row = page.locator(f"li[data-item][data-utterance='{name}']")
        row.locator("[data-audio-file]").set_input_files(str(clip))
        row.locator("[data-audio-upload]").click()
        expect(page.locator(".messages")).to_contain_text(f"Audio of utterance {order} saved")
    recorder = page.locator("li[data-item][data-utterance='m2-2'] [data-recorder]")
    recorder.get_by_role("button", name="Record").click()
    expect(recorder.locator("[data-record-status]")).to_contain_text("Recording")
    page.wait_for_timeout(1200)
    recorder.get_by_role("button", name="Stop").click()
    expect(recorder.locator("[data-take]")).to_be_visible()
    recorder.get_by_role("button", name="Keep").click()
    page.wait_for_load_state("load")
    expect(page.locator("li[data-item][data-utterance='m2-2'] [data-duration]")).to_have_text(
        re.compile(r"^1\.\d+ s$")
    )
    shot(page, "3-monologues", tmp_path)
    assert all(u.audio for u in Utterance.objects.filter(monologue__study__slug=SLUG))

    # 6. The readiness check lists what is still missing, and launching waits for it.
    page.goto(f"/studies/{SLUG}/")
    missing = findings(page)
    assert "Error The attention check needs at least one distractor scene." in missing
    assert "Error The study has no consent text for participants." in missing
    expect(page.get_by_role("button", name="Launch")).to_be_disabled()
    shot(page, "4-readiness", tmp_path)

    # 7. Fix it: a distractor scene, the consent text (previewed), the survey settings.
    page.get_by_role(
        "link", name="The attention check needs at least one distractor scene."
    ).click()
    distractor = tmp_path / "empty-room.png"
    Image.new("RGB", (800, 500), "#e0e6ef").save(distractor)
    page.set_input_files("#distractor-image", str(distractor))
    page.get_by_role("button", name="Upload").click()
    expect(page.locator(".distractor")).to_have_count(1)
    page.goto(f"/studies/{SLUG}/edit/")
    page.fill(
        "#id_consent_text",
        "# About this study\n\nYou will **listen** and click. It takes 3 minutes.",
    )
    expect(page.locator("[data-preview-for=id_consent_text] strong")).to_have_text("listen")
    page.get_by_role("button", name="Save").click()
    expect(page.locator(".messages")).to_contain_text("Saved.")
    page.goto(f"/survey/{SLUG}/settings/")
    page.fill("#id_memorise_seconds", "1")
    page.fill("#id_prolific_code_valid", "C1OK")
    page.fill("#id_prolific_code_excluded", "C1EXCL")
    page.fill("#id_prolific_code_technical", "C1TECH")
    page.get_by_role("button", name="Save the settings").click()
    expect(page.locator(".messages")).to_contain_text("Survey settings saved")

    # 8. Launch.
    page.goto(f"/studies/{SLUG}/")
    assert not [line for line in findings(page) if line.startswith("Error")]
    page.get_by_role("button", name="Launch").click()
    expect(page.locator(".study-status")).to_have_attribute("data-status", "live")
    shot(page, "5-launched", tmp_path)


def take_part(page) -> None:
    """Go through the live study as a participant with a direct link."""
    page.goto(f"/s/{SLUG}/")
    expect(page.locator(".consent-text strong")).to_have_text("listen")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=60_000)
    page.click("[data-continue]")
    for _ in range(2):
        page.wait_for_url(re.compile(r"/question/q[12]/$"))
        page.click(".hotspot[data-object='cup']")
        page.click("[data-submit]")
    page.wait_for_url(re.compile(r"/attention/$"))
    page.click(the_scene(page))
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/about-you/$"))
    page.fill("input[name=age]", "29")
    page.check("input[name=gender][value=female]")
    page.fill("input[name=native_language]", "English")
    page.get_by_role("button", name="Finish").click()
    page.wait_for_url(re.compile(r"/finish/$"))


def test_a_researcher_builds_and_launches_a_study_and_a_participant_completes_it(
    builder, participant_page, phone, tmp_path
):
    build_the_study(builder, tmp_path)

    take_part(participant_page)
    participant = Participant.objects.get(study__slug=SLUG)
    assert participant.state == State.COMPLETED and participant.attention_passed is True
    assert not participant.is_test

    builder.goto(f"/survey/{SLUG}/")
    expect(builder.locator("tfoot [data-totals] th").nth(2)).to_have_text("1")  # valid
    expect(builder.get_by_text(f"P{participant.pk}", exact=True)).to_be_visible()
    shot(builder, "6-dashboard", tmp_path)

    # The bundle: downloaded from the page, uploaded again under a new slug, an equal study.
    builder.goto(f"/studies/{SLUG}/edit/")
    with builder.expect_download() as download:
        builder.get_by_role("link", name="Download the bundle (.zip)").click()
    bundle = tmp_path / "shelf-bundle.zip"
    download.value.save_as(bundle)
    with zipfile.ZipFile(io.BytesIO(bundle.read_bytes())) as archive:
        assert "study.json" in archive.namelist()
    builder.goto("/studies/import/")
    builder.set_input_files("#id_bundle", str(bundle))
    builder.fill("#id_slug", "shelf-again")
    shot(builder, "7-import", tmp_path)
    builder.get_by_role("button", name="Import").click()
    builder.wait_for_url("**/studies/shelf-again/")
    original = study_to_dict(Study.objects.get(slug=SLUG))
    original["study"]["slug"] = "shelf-again"
    assert study_to_dict(Study.objects.get(slug="shelf-again")) == original

    # The touch check of the built study: every hotspot is tapped on a phone.
    study = Study.objects.get(slug=SLUG)
    phone.goto(question_url(study))
    sides = tap_every_hotspot(phone, study)
    assert set(sides) == {"cup", "lamp", "box"}


def test_the_dashboards_settings_link_opens_the_builders_survey_settings(page, login):
    from tests.factories import StudyFactory

    StudyFactory(slug=SLUG, title="Cups, lamps and boxes")
    login(ResearcherFactory().username)
    page.goto(f"/survey/{SLUG}/")
    page.get_by_role("link", name="Settings", exact=True).click()
    page.wait_for_url(f"**/survey/{SLUG}/settings/")
    expect(page.get_by_role("heading", level=1)).to_have_text("Survey settings")
    expect(page.locator("form.survey-settings")).to_be_visible()
