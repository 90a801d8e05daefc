"""Aligning a monologue's recording to its transcript, on speech espeak-ng makes at test time."""

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile

from studies import alignment, media
from studies.models import LexiconEntry, Recording, Word
from studies.readiness import recording_findings
from tests.factories import MonologueFactory, UtteranceFactory
from tests.speech import spoken_monologue

pytestmark = pytest.mark.django_db

TEXTS = [
    "You must take the tube with your right hand.",
    "And insert it in at the yellow-green connection here.",
    "Put it on the tube.",
]
OTHER = [
    "First take the box and put it in front of you.",
    "Open it and take the second tube out of it.",
    "Then push it firmly until it clicks.",
]


def _monologue(texts):
    monologue = MonologueFactory()
    for order, text in enumerate(texts, start=1):
        UtteranceFactory(monologue=monologue, order=order, text=text)
    return monologue


@pytest.fixture
def spoken(tmp_path):
    path, starts = spoken_monologue(TEXTS, tmp_path / "monologue.wav")
    return path, starts


def _upload(path, name=None):
    return SimpleUploadedFile(name or path.name, path.read_bytes())


def test_a_recording_is_aligned_word_by_word(spoken):
    path, starts = spoken
    monologue = _monologue(TEXTS)
    recording = alignment.recording_set(monologue=monologue, upload=_upload(path))
    recording.refresh_from_db()
    assert recording.status == Recording.Status.FINISHED, recording.error
    assert recording.source == "aligner" and recording.kind == "audio"
    assert recording.duration_seconds == pytest.approx(media.probe(path).duration)
    words = list(
        Word.objects.filter(utterance__monologue=monologue).order_by("utterance__order", "index")
    )
    assert [w.text for w in words][:3] == ["You", "must", "take"]
    assert "yellow-green" in [w.text for w in words]  # one word, pronounced as its two parts
    assert all(w.start_seconds is not None for w in words)
    ends = [w.end_seconds for w in words]
    assert ends == sorted(ends)
    # The utterances begin where espeak-ng's takes were joined (after the pauses).
    for utterance, start in zip(monologue.utterances.order_by("order"), starts, strict=True):
        assert utterance.start_seconds == pytest.approx(start, abs=0.1)
        first, last = (
            utterance.words.order_by("index").first(),
            utterance.words.order_by("index").last(),
        )
        assert (utterance.start_seconds, utterance.end_seconds) == (
            first.start_seconds,
            last.end_seconds,
        )
        text = utterance.text
        assert all(text[w.char_start : w.char_end] == w.text for w in utterance.words.all())
    assert recording.problems == [] and recording_findings(monologue.study) == []


def test_the_wrong_transcript_is_caught(spoken):
    path, _ = spoken
    monologue = _monologue(OTHER)
    recording = alignment.recording_set(monologue=monologue, upload=_upload(path))
    recording.refresh_from_db()
    findings = recording_findings(monologue.study)
    assert recording.status == Recording.Status.FAILED or recording.problems
    assert findings and all(f.level == "error" for f in findings)
    assert f"monologue {monologue.order}" in findings[0].message


def test_missing_transcript_words_are_located(spoken):
    path, _ = spoken
    monologue = _monologue(TEXTS[:2])
    recording = alignment.recording_set(monologue=monologue, upload=_upload(path))
    recording.refresh_from_db()
    findings = [f.message for f in recording_findings(monologue.study)]
    assert recording.status == Recording.Status.FINISHED
    assert any("speech after them that the transcript lacks" in m for m in findings), findings


def test_unknown_words_are_listed_and_the_lexicon_pronounces_them(tmp_path):
    texts = ["Take the zorbly tube.", "Put the zorbly tube in the box."]
    path, _ = spoken_monologue(texts, tmp_path / "zorbly.wav")
    monologue = _monologue(texts)
    recording = alignment.recording_set(monologue=monologue, upload=_upload(path))
    recording.refresh_from_db()
    assert recording.status == Recording.Status.FAILED
    assert "zorbly" in recording.error
    messages = [f.message for f in recording_findings(monologue.study)]
    assert any("no pronunciation for 1 word(s)" in m and "zorbly" in m for m in messages)
    LexiconEntry.objects.create(
        study=monologue.study, word="zorbly", pronunciation="Z AO1 R B L IY0"
    )
    recording = alignment.recording_align_queue(recording=recording)
    recording.refresh_from_db()
    assert recording.status == Recording.Status.FINISHED, recording.error
    assert recording_findings(monologue.study) == []


def test_a_changed_transcript_asks_for_alignment_again(spoken):
    path, _ = spoken
    monologue = _monologue(TEXTS)
    alignment.recording_set(monologue=monologue, upload=_upload(path))
    monologue.utterances.filter(order=3).update(text="Put it on the red tube.")
    messages = [f.message for f in recording_findings(monologue.study)]
    assert any("changed since its recording was aligned" in m for m in messages)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"just some text, not a recording" * 10, "not a recording"),
        (None, "no audio track"),
    ],
)
def test_a_file_that_is_no_recording_is_refused(tmp_path, content, message):
    monologue = _monologue(TEXTS)
    if content is None:
        import shutil
        import subprocess

        if shutil.which("ffmpeg") is None:
            pytest.skip("ffmpeg is not installed (apt-get install ffmpeg): it makes the test video")
        video = tmp_path / "silent.mp4"
        subprocess.run(
            [
                "ffmpeg",
                "-loglevel",
                "error",
                "-f",
                "lavfi",
                "-i",
                "testsrc=size=64x48:rate=10",
                "-t",
                "1",
                str(video),
            ],
            check=True,
        )
        upload = _upload(video)
    else:
        upload = SimpleUploadedFile("take.wav", content)
    with pytest.raises(alignment.RecordingRefused, match=message):
        alignment.recording_set(monologue=monologue, upload=upload)
    assert not Recording.objects.exists() and not Word.objects.exists()


def test_an_alignment_whose_worker_is_gone_fails_with_the_reason(spoken, settings):
    from datetime import timedelta

    from django.utils import timezone

    path, _ = spoken
    monologue = _monologue(TEXTS)
    settings.TASKS = {"default": {"BACKEND": "django_tasks.backends.dummy.DummyBackend"}}
    recording = alignment.recording_set(monologue=monologue, upload=_upload(path))
    long_ago = timezone.now() - timedelta(hours=1)
    Recording.objects.filter(pk=recording.pk).update(
        status="running", worker="gone:1", heartbeat_at=long_ago, progress_at=long_ago
    )
    assert alignment.recordings_stalled_fail() == 1
    recording.refresh_from_db()
    assert recording.status == "failed" and "its worker stopped" in recording.error
    # Align again queues it afresh, and it aligns.
    settings.TASKS = {"default": {"BACKEND": "django_tasks.backends.immediate.ImmediateBackend"}}
    recording = alignment.recording_align_queue(recording=recording)
    assert recording.status == "finished" and recording.worker


def test_editing_the_transcript_aligns_the_recording_again(spoken):
    from studies.monologues import utterance_update

    path, _ = spoken
    monologue = _monologue(TEXTS)
    alignment.recording_set(monologue=monologue, upload=_upload(path))
    utterance = monologue.utterances.get(order=3)
    utterance_update(utterance=utterance, text="Put it on the red tube.")
    recording = Recording.objects.get(monologue=monologue)
    assert recording.status == Recording.Status.FINISHED
    assert [w.text for w in utterance.words.order_by("index")] == [
        "Put",
        "it",
        "on",
        "the",
        "red",
        "tube",
    ]
    # "red" was never said: the fit is no longer clean, and readiness says so.
    assert recording_findings(monologue.study) != [] or recording.problems != []
