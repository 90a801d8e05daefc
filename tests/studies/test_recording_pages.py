"""The builder's recording, timing and lexicon pages: uploads, downloads, refusals."""

import html

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse

from studies.models import LexiconEntry, Recording, Study, Word
from tests.factories import MonologueFactory, StudyFactory, UtteranceFactory
from tests.speech import spoken_monologue

pytestmark = pytest.mark.django_db

TEXTS = ["Take the zorbly tube with your right hand.", "Put it on the box."]
ZORBLY = "Z AO1 R B L IY0"


@pytest.fixture
def monologue():
    study = StudyFactory(status=Study.DRAFT)
    monologue = MonologueFactory(study=study, slug="m1", order=1, title="First")
    for order, text in enumerate(TEXTS, start=1):
        UtteranceFactory(monologue=monologue, order=order, text=text)
    return monologue


@pytest.fixture
def take(tmp_path):
    path, _ = spoken_monologue(TEXTS, tmp_path / "take.wav")
    return path.read_bytes()


def _post(client, monologue, **data):
    return client.post(
        reverse("study-monologues", args=[monologue.study.slug]),
        {"monologue": monologue.pk, **data},
        follow=True,
    )


def _page(response) -> str:
    return html.unescape(response.content.decode())


def test_a_recording_uploads_is_aligned_once_its_words_are_pronounced(rclient, monologue, take):
    response = _post(
        rclient,
        monologue,
        action="recording-upload",
        recording=SimpleUploadedFile("take.mp3", take),
    )
    page = _page(response)
    assert (
        "Recording of First saved" in page
        and "could not be aligned: no pronunciation for zorbly" in page
    )
    recording = Recording.objects.get(monologue=monologue)
    assert recording.file.name.endswith("recordings/m1.wav")  # named by its content
    lexicon = rclient.get(reverse("study-lexicon", args=[monologue.study.slug]))
    assert 'data-lexicon-missing="zorbly"' in lexicon.content.decode()
    response = rclient.post(
        reverse("study-lexicon", args=[monologue.study.slug]),
        {"action": "entry-set", "word": "zorbly", "pronunciation": ZORBLY.lower()},
        follow=True,
    )
    assert f"Saved: zorbly is said {ZORBLY}." in _page(response)
    recording.refresh_from_db()
    assert recording.status == "finished" and recording.problems == []
    page = _page(rclient.get(reverse("study-monologues", args=[monologue.study.slug])))
    assert "Aligned" in page and "13 of 13 words timed" in page


@pytest.mark.parametrize(
    ("word", "pronunciation", "message"),
    [
        ("zorbly", "Z OR B L IY", "Not ARPAbet phones of the model: OR"),
        ("zorbly", "", "Write the phones separated by spaces"),
        ("two words", "T UW", "is not one word of a transcript"),
        ("", "T UW", "Write the word as the transcript spells it."),
        ("z" * 101, "Z", "A word has at most 100 characters."),
    ],
)
def test_a_bad_lexicon_entry_is_refused_with_the_reason(
    rclient, monologue, word, pronunciation, message
):
    response = rclient.post(
        reverse("study-lexicon", args=[monologue.study.slug]),
        {"action": "entry-set", "word": word, "pronunciation": pronunciation},
        follow=True,
    )
    assert message in _page(response)
    assert not LexiconEntry.objects.exists()


@pytest.fixture
def aligned(rclient, monologue, take):
    LexiconEntry.objects.create(study=monologue.study, word="zorbly", pronunciation=ZORBLY)
    _post(
        rclient,
        monologue,
        action="recording-upload",
        recording=SimpleUploadedFile("take.wav", take),
    )
    recording = Recording.objects.get(monologue=monologue)
    assert recording.status == "finished", recording.error
    return recording


@pytest.mark.parametrize("kind", ["textgrid", "eaf"])
def test_timing_exports_and_imports_back(rclient, monologue, aligned, kind):
    url = reverse("study-monologue-timing", args=[monologue.study.slug, monologue.pk, kind])
    response = rclient.get(url)
    assert response.status_code == 200
    assert response["Content-Disposition"].endswith(
        f'-m1.{"TextGrid" if kind == "textgrid" else "eaf"}"'
    )
    data = response.content
    assert b"zorbly" in data and b"Put it on the box." in data
    words = list(
        Word.objects.filter(utterance__monologue=monologue).order_by("utterance__order", "index")
    )
    Word.objects.filter(pk=words[0].pk).update(start_seconds=0.0, end_seconds=0.01)
    name = f"m1.{'TextGrid' if kind == 'textgrid' else 'eaf'}"
    page = _page(
        _post(rclient, monologue, action="timing-import", timing=SimpleUploadedFile(name, data))
    )
    assert f"Imported the timing of First from {name}." in page
    aligned.refresh_from_db()
    assert aligned.source == kind
    again = list(
        Word.objects.filter(utterance__monologue=monologue).order_by("utterance__order", "index")
    )
    times = [t for w in again for t in (w.start_seconds, w.end_seconds)]
    assert times == pytest.approx(
        [t for w in words for t in (w.start_seconds, w.end_seconds)], abs=0.0011
    )


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("m1.TextGrid", b"not a textgrid", "the file is not a Praat TextGrid it can read"),
        ("m1.eaf", b"<ANNOTATION_DOCUMENT", "the file is not an ELAN .eaf file it can read"),
        (
            "m1.eaf",
            b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "b">]><x/>',
            "declares a document type",
        ),
        ("m1.txt", b"words", "a timing file is a Praat .TextGrid or an ELAN .eaf"),
    ],
)
def test_a_bad_timing_file_is_refused_and_changes_nothing(
    rclient, monologue, aligned, name, content, message
):
    before = list(Word.objects.values_list("start_seconds", "end_seconds"))
    page = _page(
        _post(rclient, monologue, action="timing-import", timing=SimpleUploadedFile(name, content))
    )
    assert message in page
    assert list(Word.objects.values_list("start_seconds", "end_seconds")) == before


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda t: t.replace(b'"zorbly"', b'"sorbly"'),
            "word 3 of the tier is “sorbly” where the transcript has “zorbly”",
        ),
        (
            lambda t: t.replace(b'"box"', b'""'),
            "the tier “words” has 12 words; the transcript has 13",
        ),
        (
            lambda t: t.replace(b'name = "words"', b'name = "mots"'),
            "the TextGrid has no tier named “words”",
        ),
    ],
)
def test_a_textgrid_that_does_not_fit_the_transcript_is_refused(
    rclient, monologue, aligned, edit, message
):
    url = reverse("study-monologue-timing", args=[monologue.study.slug, monologue.pk, "textgrid"])
    data = edit(rclient.get(url).content)
    before = list(Word.objects.values_list("start_seconds", "end_seconds"))
    page = _page(
        _post(
            rclient,
            monologue,
            action="timing-import",
            timing=SimpleUploadedFile("m1.TextGrid", data),
        )
    )
    assert message in page
    assert list(Word.objects.values_list("start_seconds", "end_seconds")) == before
    aligned.refresh_from_db()
    assert aligned.source == "aligner"


@pytest.mark.parametrize(
    ("content", "name", "message"),
    [
        (
            b"<svg xmlns='http://www.w3.org/2000/svg'/>",
            "take.wav",
            "take.wav: the file's content is not a recording",
        ),
        (b"", "take.mp3", "take.mp3: the file's content is not a recording"),
    ],
)
def test_a_bad_recording_is_refused_with_the_reason(rclient, monologue, content, name, message):
    page = _page(
        _post(
            rclient,
            monologue,
            action="recording-upload",
            recording=SimpleUploadedFile(name, content),
        )
    )
    assert message in page
    assert not Recording.objects.exists()


def test_no_timing_without_a_recording_and_no_unknown_format(rclient, monologue):
    for kind in ("textgrid", "csv"):
        url = reverse("study-monologue-timing", args=[monologue.study.slug, monologue.pk, kind])
        assert rclient.get(url).status_code == 404


def test_a_recording_is_removed_with_its_times(rclient, monologue, aligned):
    page = _page(_post(rclient, monologue, action="recording-remove"))
    assert "Removed the recording of First." in page
    assert not Recording.objects.exists()
    assert not Word.objects.filter(start_seconds__isnull=False).exists()
    assert not monologue.utterances.filter(start_seconds__isnull=False).exists()


def test_a_queued_alignment_is_followed_until_a_worker_takes_it(
    rclient, monologue, take, database_tasks
):
    _post(
        rclient,
        monologue,
        action="recording-upload",
        recording=SimpleUploadedFile("take.wav", take),
    )
    recording = Recording.objects.get(monologue=monologue)
    assert recording.status == "queued" and recording.task_id
    page = _page(rclient.get(reverse("study-monologues", args=[monologue.study.slug])))
    url = reverse("study-monologue-alignment", args=[monologue.study.slug, monologue.pk])
    assert f'data-status-url="{url}"' in page and "Alignment queued" in page
    status = rclient.get(url).json()
    assert (status["status"], status["label"], status["error"]) == ("queued", "Queued", "")
    other = MonologueFactory(study=monologue.study, slug="m2", order=2)
    assert (
        rclient.get(
            reverse("study-monologue-alignment", args=[monologue.study.slug, other.pk])
        ).status_code
        == 404
    )


@pytest.mark.parametrize(
    ("limit", "value", "message"),
    [
        ("MAX_RECORDING_BYTES", 1000, "take.wav: the file is larger than 0 MB"),
        ("MAX_RECORDING_SECONDS", 1, "take.wav: the recording lasts 0 minutes; at most 0 minutes"),
    ],
)
def test_a_recording_over_a_limit_is_refused(
    rclient, monologue, take, monkeypatch, limit, value, message
):
    from studies import alignment

    monkeypatch.setattr(alignment, limit, value)
    page = _page(
        _post(
            rclient,
            monologue,
            action="recording-upload",
            recording=SimpleUploadedFile("take.wav", take),
        )
    )
    assert message in page
    assert not Recording.objects.exists()


def test_a_video_in_a_container_browsers_do_not_play_is_refused(rclient, monologue, tmp_path):
    import shutil
    import subprocess

    if shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg is not installed (apt-get install ffmpeg): it makes the test video")
    video = tmp_path / "take.mkv"
    subprocess.run(
        ["ffmpeg", "-loglevel", "error", "-f", "lavfi", "-i", "testsrc=size=64x48:rate=10", "-f", "lavfi",
         "-i", "sine=frequency=440", "-t", "1", "-c:v", "mpeg4", "-c:a", "pcm_s16le", str(video)],
        check=True,
    )  # fmt: skip
    page = _page(
        _post(
            rclient,
            monologue,
            action="recording-upload",
            recording=SimpleUploadedFile("take.mkv", video.read_bytes()),
        )
    )
    assert (
        "the content is matroska video; a monologue's recording is MP4, WebM or MOV video" in page
    )
    assert not Recording.objects.exists()
