"""Many files at once in Chromium: matched by name, confirmed, uploaded with progress, no reload."""

import base64

import pytest
from playwright.sync_api import expect

from studies.alignment import recording_align_execute
from studies.models import DistractorScene, Recording, Study, Utterance, Word
from studies.monologues import monologues_from_transcript
from tests.browser.axe import violations
from tests.browser.test_monologue_builder import built_study, sign_in
from tests.factories import StudyFactory
from tests.media import raster, wav_silence
from tests.speech import spoken_monologue

pytestmark = pytest.mark.django_db(transaction=True)

expect.set_options(timeout=20_000)


def drop(page, selector, files):
    """Drop files ({name: bytes}) on the element, as a file manager's drag does."""
    payload = [
        {"name": name, "data": base64.b64encode(data).decode()} for name, data in files.items()
    ]
    page.evaluate(
        """([selector, files]) => {
          const transfer = new DataTransfer();
          for (const file of files) {
            const bytes = Uint8Array.from(atob(file.data), (c) => c.charCodeAt(0));
            transfer.items.add(new File([bytes], file.name));
          }
          const zone = document.querySelector(selector);
          for (const type of ["dragenter", "dragover", "drop"]) {
            zone.dispatchEvent(new DragEvent(type, { dataTransfer: transfer, bubbles: true, cancelable: true }));
          }
        }""",
        [selector, payload],
    )


def row(page, name):
    return page.locator(f"tr[data-bulk-row='{name}']")


@pytest.mark.strict_csp
def test_dropped_audio_is_matched_confirmed_and_uploaded_per_utterance_without_a_reload(page):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    page.evaluate("window.notReloaded = true")
    drop(
        page,
        "[data-drop-zone]",
        {
            "m1u1.wav": wav_silence(1.25),
            "m1-3.wav": wav_silence(0.5),
            "m2u2.wav": b"this is not audio at all",
            "m3u1.wav": wav_silence(0.5),
        },
    )
    expect(page.locator("[data-bulk-summary]")).to_have_text(
        "4 files, 3 matched. Nothing is stored until you upload."
    )
    expect(row(page, "m1u1.wav")).to_contain_text("m1-1")
    expect(row(page, "m1-3.wav")).to_contain_text("m1-3")
    expect(row(page, "m3u1.wav")).to_contain_text(
        "Not uploaded: its name fits no place on this page."
    )
    expect(page.locator("[data-bulk-missing]")).to_have_text("Without a file: m1-2, m2-1.")
    assert not Utterance.objects.filter(monologue__study=study).exclude(audio="").exists()
    assert violations(page, "[data-bulk]") == []

    page.get_by_role("button", name="Upload 3 files").click()
    expect(page.locator("[data-bulk-summary]")).to_have_text(
        "2 files stored, 1 refused (see the table)."
    )
    expect(row(page, "m1u1.wav").locator("[data-bulk-status]")).to_have_text(
        "Audio of utterance 1 saved: 1.25 s."
    )
    # The same check and message as a single upload's.
    expect(row(page, "m2u2.wav").locator("[data-bulk-status]")).to_contain_text(
        "Refused: m2u2.wav: the file's content is no audio format this app accepts"
    )
    expect(page.locator("li[data-utterance='m1-1'] [data-duration]")).to_have_text("1.25 s")
    expect(page.locator("li[data-utterance='m1-3'] [data-duration]")).to_have_text("0.50 s")
    assert page.evaluate("window.notReloaded") is True
    with_audio = Utterance.objects.filter(monologue__study=study).exclude(audio="")
    assert sorted((u.monologue.slug, u.order) for u in with_audio) == [("m1", 1), ("m1", 3)]


@pytest.mark.strict_csp
def test_files_named_otherwise_go_by_order_only_when_they_are_as_many(page):
    study = built_study()
    sign_in(page)
    page.goto("/studies/built/monologues/")
    page.set_input_files(
        "[data-bulk-files]",
        [
            {"name": f"take{n}.wav", "mimeType": "audio/wav", "buffer": wav_silence(0.25 * n)}
            for n in (1, 2)
        ],
    )
    expect(row(page, "take1.wav")).to_contain_text(
        "Not uploaded: no name fits, and 2 files for 5 places cannot be matched by order."
    )
    expect(page.get_by_role("button", name="Upload 0 files")).to_be_disabled()
    page.set_input_files(
        "[data-bulk-files]",
        [
            {"name": f"take{n}.wav", "mimeType": "audio/wav", "buffer": wav_silence(0.25 * n)}
            for n in (1, 2, 3, 4, 10)
        ],
    )
    expect(row(page, "take10.wav")).to_contain_text("m2-2 (by order)")
    expect(row(page, "take4.wav")).to_contain_text("m2-1 (by order)")
    page.get_by_role("button", name="Upload 5 files").click()
    expect(page.locator("[data-bulk-summary]")).to_have_text("5 files stored.")
    last = Utterance.objects.get(monologue__study=study, monologue__slug="m2", order=2)
    assert last.audio.name.endswith("m2-2.wav")


@pytest.mark.strict_csp
def test_dropped_pictures_become_distractor_scenes_and_a_bad_one_is_refused(page):
    study = StudyFactory(slug="pictures")
    sign_in(page)
    page.goto("/studies/pictures/distractors/")
    drop(
        page,
        "[data-drop-zone]",
        {
            "kitchen.png": raster(40, 30),
            "garden.jpg": raster(40, 30, "JPEG"),
            "fake.png": b"GIF89a",
        },
    )
    expect(page.locator("[data-bulk-rows] tr")).to_have_count(3)
    assert not DistractorScene.objects.filter(study=study).exists()
    page.get_by_role("button", name="Upload 3 files").click()
    expect(page.locator("[data-bulk-summary]")).to_have_text(
        "2 files stored, 1 refused (see the table)."
    )
    expect(row(page, "fake.png").locator("[data-bulk-status]")).to_contain_text("Refused: fake.png")
    expect(page.locator("[data-distractor-count]")).to_have_text("2 distractor scenes")
    expect(page.locator("li[data-distractor] img")).to_have_count(2)
    labels = list(
        DistractorScene.objects.filter(study=study)
        .order_by("order")
        .values_list("label", flat=True)
    )
    assert labels == ["garden", "kitchen"]  # in the order of their names


MONOLOGUES = [
    ["Take the tube.", "Now insert it."],
    ["Open the box.", "Put it down."],
]


@pytest.mark.strict_csp
def test_a_study_is_built_from_one_recording_per_monologue_by_dropping_files(page, tmp_path):
    study = StudyFactory(slug="recorded", status=Study.DRAFT)
    transcript = "\n\n".join("\n".join(texts) for texts in MONOLOGUES)
    monologues_from_transcript(study=study, text=transcript)
    files = {}
    for number, texts in enumerate(MONOLOGUES, start=1):
        path, _ = spoken_monologue(texts, tmp_path / f"m{number}.wav")
        files[f"m{number}.wav"] = path.read_bytes()
    files["m3.wav"] = files["m1.wav"]  # no third monologue
    sign_in(page)
    page.goto("/studies/recorded/monologues/")
    page.evaluate("window.notReloaded = true")
    page.get_by_label("one recording per monologue").check()
    drop(page, "[data-drop-zone]", files)
    expect(page.locator("[data-bulk-summary]")).to_have_text(
        "3 files, 2 matched. Nothing is stored until you upload."
    )
    expect(row(page, "m2.wav")).to_contain_text("m2")
    expect(row(page, "m3.wav")).to_contain_text(
        "Not uploaded: its name fits no place on this page."
    )
    assert not Recording.objects.filter(monologue__study=study).exists()
    page.get_by_role("button", name="Upload 2 files").click()
    expect(page.locator("[data-bulk-summary]")).to_have_text("2 files stored.")
    expect(row(page, "m1.wav").locator("[data-bulk-status]")).to_contain_text("Recording of")
    expect(page.locator("li[data-monologue='m2'] [data-recording-saved]")).to_contain_text(
        "Recording of"
    )
    assert page.evaluate("window.notReloaded") is True
    recordings = Recording.objects.filter(monologue__study=study).order_by("monologue__order")
    assert [r.monologue.slug for r in recordings] == ["m1", "m2"]
    # The worker aligns them (here, in the test's process), and the words light up.
    for recording in recordings:
        if recording.is_pending:
            recording_align_execute(recording_id=recording.pk)
    assert not Word.objects.filter(
        utterance__monologue__study=study, start_seconds__isnull=True
    ).exists()
    page.goto("/studies/recorded/monologues/m2/")
    page.get_by_role("button", name="Play 2").click()
    page.wait_for_function(
        """() => { const found = CSS.highlights.get("spoken-word");
          return found && [...found].some((range) => range.toString() === "down"); }"""
    )
