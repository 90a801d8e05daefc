"""WebM durations read through studies.media: stated, from the blocks' timestamps, and refusals."""

import shutil
import subprocess

import pytest

from studies.audio import AudioError, audio_duration
from tests.media import webm_audio

# TrackType (0x83), its 8-byte size 1, and 1: a video track.
VIDEO_TYPE = b"\x83\x01\x00\x00\x00\x00\x00\x00\x01\x01"


def webm_duration(data: bytes) -> float:
    return audio_duration(data, "take.webm")


@pytest.mark.parametrize("seconds", [0.04, 0.5, 1.0, 2.48, 7.3])
def test_a_live_recording_without_duration_is_timed_by_its_blocks(seconds):
    # Segment and clusters of unknown size, no Duration element: Chromium's MediaRecorder.
    assert webm_duration(webm_audio(seconds)) == pytest.approx(seconds, abs=0.001)


def test_a_stated_duration_is_used():
    data = webm_audio(3.0, stated_duration=True, live=False)
    assert webm_duration(data) == pytest.approx(3.0)


def test_sized_clusters_are_read_as_well():
    assert webm_duration(webm_audio(1.5, live=False)) == pytest.approx(1.5, abs=0.001)


def test_a_recording_cut_short_keeps_the_blocks_before_the_cut():
    data = webm_audio(2.0)
    assert 0.5 < webm_duration(data[: len(data) // 2]) < 1.0


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"\x1a\x45\xdf\xa3", "the file's content is not a recording this app can read"),
        (b"\x1a\x45\xdf\xa3\x00", "the file's content is not a recording this app can read"),
        (
            webm_audio(1.0).replace(VIDEO_TYPE[:-1] + b"\x02", VIDEO_TYPE, 1),
            "the file holds neither audio nor video",
        ),
        # A header without blocks: the library's own reason, whichever it gives.
        (webm_audio(0.0), ""),
    ],
)
def test_what_is_not_a_webm_audio_file_is_refused_with_the_reason(data, reason):
    with pytest.raises(AudioError) as refusal:
        webm_duration(data)
    assert str(refusal.value).startswith(
        f"take.webm: the duration of this WEBM file cannot be read ({reason}"
    )


def test_ogg_content_under_a_webm_name_is_refused():
    with pytest.raises(AudioError, match="the file's content is Ogg audio, not WebM"):
        webm_duration(b"OggS\0\0\0\0")


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
@pytest.mark.parametrize("live", [False, True])
def test_agrees_with_ffmpeg_on_a_real_opus_recording(tmp_path, live):
    target = tmp_path / "tone.webm"
    command = ["ffmpeg", "-v", "error", "-f", "lavfi", "-i", "sine=frequency=440:duration=2.3"]
    # -live 1 writes no Duration and unknown-size clusters, as browsers do.
    command += ["-c:a", "libopus", *(["-live", "1"] if live else []), str(target)]
    subprocess.run(command, check=True, timeout=60)
    assert webm_duration(target.read_bytes()) == pytest.approx(2.3, abs=0.05)
