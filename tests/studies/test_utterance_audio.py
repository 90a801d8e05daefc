"""Audio per utterance: every format's upload and duration, content checks, renditions, readiness."""

import html
import shutil
import subprocess
from pathlib import Path, PurePosixPath

import pytest
from django.urls import reverse

from studies import renditions
from studies.audio import AudioError, audio_duration, audio_kind, stored_audio_duration
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.media import MediaError
from studies.models import Study, Utterance
from studies.readiness import study_readiness
from tests.factories import MonologueFactory, StudyFactory, UtteranceFactory
from tests.media import m4a_silence, mp3_silence, wav_silence, webm_audio

pytestmark = pytest.mark.django_db

OGG = (Path(DEMO_BUNDLE) / "media" / "audio" / "m1-1.ogg").read_bytes()
HAS_FFMPEG = shutil.which("ffmpeg") is not None
needs_ffmpeg = pytest.mark.skipif(not HAS_FFMPEG, reason="ffmpeg is not installed")
RECORDINGS = Path(__file__).parent / "recordings"

FORMATS = {
    "ogg": (OGG, 2.81),
    "mp3": (mp3_silence(1.2), 1.2),
    "wav": (wav_silence(0.75), 0.75),
    "m4a": (m4a_silence(2.0), 2.0),
    "webm": (webm_audio(1.6), 1.6),
}


@pytest.fixture
def utterance():
    # A draft being built: a live study's audio may be replaced but not removed.
    monologue = MonologueFactory(study=StudyFactory(status=Study.DRAFT), slug="m1", order=1)
    return UtteranceFactory(monologue=monologue, order=1, text="Look at the tube.")


def _failing_rendition(source, target):
    raise MediaError("the recording cannot be transcoded (test)")


@pytest.fixture
def no_ffmpeg(monkeypatch):
    """Run as where no rendition can be made (and faster: nothing is transcoded)."""
    monkeypatch.setattr(renditions, "aac_rendition", _failing_rendition)


def _upload(client, utterance, data, name, **headers):
    from django.core.files.uploadedfile import SimpleUploadedFile

    return client.post(
        reverse("study-monologues", args=[utterance.monologue.study.slug]),
        {
            "action": "audio-upload",
            "utterance": utterance.pk,
            "audio": SimpleUploadedFile(name, data),
        },
        **headers,
    )


@pytest.mark.parametrize("suffix", sorted(FORMATS))
def test_every_format_has_its_duration_read(suffix):
    data, seconds = FORMATS[suffix]
    assert audio_duration(data, f"clip.{suffix}") == pytest.approx(seconds, abs=0.03)


@pytest.mark.parametrize("suffix", sorted(FORMATS))
def test_every_format_uploads_shows_its_duration_and_plays_in_place(
    client, researcher, utterance, no_ffmpeg, suffix
):
    data, seconds = FORMATS[suffix]
    client.force_login(researcher)
    response = _upload(client, utterance, data, f"take.{suffix}", follow=True)
    assert f"Audio of utterance 1 saved: {seconds:.2f} s." in response.content.decode()
    utterance.refresh_from_db()
    stored = {"ogg": ".ogg", "mp3": ".mp3", "wav": ".wav", "m4a": ".m4a", "webm": ".webm"}
    assert utterance.audio.name.endswith(f"/audio/m1-1{stored[suffix]}")
    assert stored_audio_duration(utterance.audio) == pytest.approx(seconds, abs=0.03)
    page = client.get(reverse("study-monologues", args=[utterance.monologue.study.slug]))
    page = page.content.decode()
    assert "<audio controls" in page and f'src="{utterance.audio.url}"' in page
    assert f"{seconds:.2f} s" in page


def test_a_file_is_judged_and_named_by_its_content(client, researcher, utterance, no_ffmpeg):
    client.force_login(researcher)
    _upload(client, utterance, wav_silence(0.5), "take.mp3")
    utterance.refresh_from_db()
    assert utterance.audio.name.endswith("m1-1.wav")


@pytest.mark.parametrize(
    ("data", "name", "message"),
    [
        (b"<html>not audio</html>", "take.mp3", "take.mp3: the file's content is no audio format"),
        (b"ID3 not really an mp3", "take.mp3", "the duration of this MP3 file cannot be read"),
        (b"\x1aE\xdf\xa3webm", "take.webm", "the duration of this WEBM file cannot be read"),
        (b"OggS" + bytes(60), "take.ogg", "the duration of this OGG file cannot be read"),
    ],
)
def test_bad_uploads_are_refused_with_the_reason_and_nothing_is_stored(
    client, researcher, utterance, data, name, message
):
    client.force_login(researcher)
    response = _upload(client, utterance, data, name, follow=True)
    assert message in html.unescape(response.content.decode())
    answer = _upload(client, utterance, data, name, HTTP_ACCEPT="application/json")
    assert answer.status_code == 400 and message in answer.json()["error"]
    utterance.refresh_from_db()
    assert not utterance.audio


def test_uploads_over_the_size_cap_are_refused_unread(client, researcher, utterance, monkeypatch):
    from studies.builder import monologue_views

    monkeypatch.setattr(monologue_views, "MAX_AUDIO_BYTES", 1024 * 1024)
    client.force_login(researcher)
    big = wav_silence(70, rate=8000)  # 1.1 MB
    answer = _upload(client, utterance, big, "long.wav", HTTP_ACCEPT="application/json")
    assert answer.json()["error"] == "long.wav: the file is larger than 1 MB"
    utterance.refresh_from_db()
    assert not utterance.audio


def test_content_and_suffix_must_agree_for_imports():
    with pytest.raises(AudioError, match="the file's content is WAV audio, not MP3"):
        audio_duration(wav_silence(0.5), "m1-1.mp3")
    assert audio_kind(b"\xff\xfb\x14\xc0") == "MP3" and audio_kind(b"nothing") is None


def test_replacing_audio_deletes_the_old_file_after_commit(
    client, researcher, utterance, no_ffmpeg, django_capture_on_commit_callbacks
):
    client.force_login(researcher)
    with django_capture_on_commit_callbacks(execute=True):
        _upload(client, utterance, wav_silence(0.5), "a.wav")
    utterance.refresh_from_db()
    first = utterance.audio.name
    storage = utterance.audio.storage
    with django_capture_on_commit_callbacks(execute=True):
        _upload(client, utterance, mp3_silence(0.5), "b.mp3")
    utterance.refresh_from_db()
    assert utterance.audio.name.endswith("m1-1.mp3") and not storage.exists(first)
    with django_capture_on_commit_callbacks(execute=True):
        client.post(
            reverse("study-monologues", args=[utterance.monologue.study.slug]),
            {"action": "audio-remove", "utterance": utterance.pk},
        )
    assert not Utterance.objects.get(pk=utterance.pk).audio
    assert not storage.exists(utterance.audio.name)


def _safari_warnings(study):
    return [f.message for f in study_readiness(study=study) if "Safari" in f.message]


def test_without_a_rendition_ogg_and_webm_get_a_readiness_warning(
    client, researcher, utterance, no_ffmpeg
):
    client.force_login(researcher)
    study = utterance.monologue.study
    second = UtteranceFactory(monologue=utterance.monologue, order=2)
    _upload(client, utterance, OGG, "take.ogg")
    _upload(client, second, webm_audio(1.0), "take.webm")
    assert not any(u.audio_universal for u in Utterance.objects.filter(monologue__study=study))
    (warning,) = _safari_warnings(study)
    assert warning.startswith("2 utterance(s) have Ogg or WebM audio")
    assert "Upload them again (an upload adds a rendition every browser plays)" in warning
    finding = next(f for f in study_readiness(study=study) if "Safari" in f.message)
    assert finding.level == "warning"
    assert finding.url == reverse("study-monologues", args=[study.slug])
    _upload(client, utterance, mp3_silence(1.0), "take.mp3")
    _upload(client, second, m4a_silence(1.0), "take.m4a")
    assert _safari_warnings(study) == []


@pytest.mark.parametrize("suffix", ["ogg", "webm"])
def test_ogg_and_webm_get_an_aac_rendition(client, researcher, utterance, suffix):
    # A browser's real Opus recording: the hand-built WebM frames do not decode.
    data = (RECORDINGS / "chromium-156.webm").read_bytes() if suffix == "webm" else OGG
    client.force_login(researcher)
    response = _upload(client, utterance, data, f"take.{suffix}", follow=True)
    assert "(with a rendition for Safari and iOS)" in response.content.decode()
    utterance.refresh_from_db()
    assert utterance.audio.name.endswith(f"m1-1.{suffix}")
    assert utterance.audio_universal.name.endswith(".m4a")
    original = stored_audio_duration(utterance.audio)
    assert stored_audio_duration(utterance.audio_universal) == pytest.approx(original, abs=0.1)
    assert _safari_warnings(utterance.monologue.study) == []
    html = client.get(reverse("study-monologues", args=[utterance.monologue.study.slug]))
    assert (
        f'<source src="{utterance.audio_universal.url}" type="audio/mp4">' in html.content.decode()
    )


def test_mp3_needs_no_rendition(client, researcher, utterance):
    client.force_login(researcher)
    _upload(client, utterance, mp3_silence(1.0), "take.mp3")
    utterance.refresh_from_db()
    assert utterance.audio and not utterance.audio_universal


def test_a_failing_rendition_leaves_the_original_alone(client, researcher, utterance, monkeypatch):
    monkeypatch.setattr(renditions, "aac_rendition", _failing_rendition)
    client.force_login(researcher)
    _upload(client, utterance, OGG, "take.ogg")
    utterance.refresh_from_db()
    assert utterance.audio and not utterance.audio_universal


def test_survey_reads_durations_through_the_one_reader(utterance, no_ffmpeg, client, researcher):
    from survey.services import cells

    client.force_login(researcher)
    _upload(client, utterance, webm_audio(2.2), "take.webm")
    utterance.refresh_from_db()
    # The survey's cells time their audio with the studies' one reader, not one of their own.
    assert cells.stored_audio_duration is stored_audio_duration
    assert cells.stored_audio_duration(utterance.audio) == pytest.approx(2.2, abs=0.01)


@pytest.mark.parametrize(
    ("name", "seconds"),
    # What Chromium 156's MediaRecorder wrote for 1.5 s of its fake microphone: an MP4 of
    # Opus fragments whose header states 0.007 s, and a WebM with no Duration element.
    [("chromium-156.m4a", 1.461), ("chromium-156.webm", 1.5)],
)
def test_browser_recordings_have_their_real_duration(name, seconds):
    data = (RECORDINGS / name).read_bytes()
    assert audio_duration(data, name) == pytest.approx(seconds, abs=0.001)


@needs_ffmpeg
def test_fragmented_aac_is_timed_by_its_fragments(tmp_path):
    target = tmp_path / "fragments.m4a"
    subprocess.run(
        ["ffmpeg", "-v", "error", "-f", "lavfi", "-i", "sine=duration=2.2", "-c:a", "aac",
         "-movflags", "frag_keyframe+empty_moov+default_base_moof", "-f", "mp4", str(target)],
        check=True,
        timeout=60,
    )  # fmt: skip
    assert audio_duration(target.read_bytes(), "fragments.m4a") == pytest.approx(2.2, abs=0.05)


def test_a_damaged_header_is_refused():
    data = bytearray((RECORDINGS / "chromium-156.m4a").read_bytes())
    at = data.index(b"moov")
    data[at - 4 : at] = (2).to_bytes(4, "big")  # a box smaller than its own header
    with pytest.raises(AudioError, match="the duration of this M4A file cannot be read"):
        audio_duration(bytes(data), "take.m4a")


def _remove(client, utterance):
    return client.post(
        reverse("study-monologues", args=[utterance.monologue.study.slug]),
        {"action": "audio-remove", "utterance": utterance.pk},
        HTTP_ACCEPT="application/json",
    )


def test_a_live_studys_audio_cannot_be_removed(
    client, researcher, utterance, no_ffmpeg, django_capture_on_commit_callbacks
):
    client.force_login(researcher)
    with django_capture_on_commit_callbacks(execute=True):
        _upload(client, utterance, wav_silence(0.5), "a.wav")
    Study.objects.filter(pk=utterance.monologue.study_id).update(status=Study.LIVE)
    utterance.refresh_from_db()
    stored, storage = utterance.audio.name, utterance.audio.storage
    with django_capture_on_commit_callbacks(execute=True):
        response = _remove(client, utterance)
    assert response.status_code == 409
    title = utterance.monologue.title
    assert response.json()["problems"] == [
        f"The audio of utterance 1 of {title} cannot be removed while the study is live: its "
        "participants would hear nothing. Upload another recording instead, or close the study "
        "first."
    ]
    assert Utterance.objects.get(pk=utterance.pk).audio.name == stored and storage.exists(stored)
    assert Study.objects.get(pk=utterance.monologue.study_id).status == Study.LIVE
    # Replacing it keeps the study playable, so that is allowed.
    assert _upload(client, utterance, mp3_silence(0.5), "b.mp3").status_code == 302


def test_audio_participants_heard_can_be_neither_replaced_nor_removed(
    client, researcher, utterance, no_ffmpeg, django_capture_on_commit_callbacks
):
    from survey.models import Cell, Participant

    client.force_login(researcher)
    with django_capture_on_commit_callbacks(execute=True):
        _upload(client, utterance, wav_silence(0.5), "a.wav")
    study = utterance.monologue.study
    Study.objects.filter(pk=study.pk).update(status=Study.CLOSED)
    cell = Cell.objects.create(study=study, monologue=utterance.monologue, prefix=1)
    Participant.objects.create(
        study=study, token="heard-it", platform=Participant.Platform.DIRECT, cell=cell
    )
    utterance.refresh_from_db()
    stored, storage = utterance.audio.name, utterance.audio.storage
    refusal = (
        f"The audio of utterance 1 of {utterance.monologue.title} cannot change: 1 participant heard it before "
        "answering. To change it, duplicate the study (its material, without data) and edit the "
        "copy."
    )
    with django_capture_on_commit_callbacks(execute=True):
        replaced = _upload(
            client, utterance, mp3_silence(0.5), "b.mp3", HTTP_ACCEPT="application/json"
        )
        removed = _remove(client, utterance)
    for response in (replaced, removed):
        assert response.status_code == 409
        assert response.json()["problems"] == [refusal]
    assert Utterance.objects.get(pk=utterance.pk).audio.name == stored and storage.exists(stored)
    assert len(storage.listdir(str(PurePosixPath(stored).parent))[1]) == 1
