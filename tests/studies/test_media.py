"""The media library: probing, decoding, cutting and the AAC rendition, on real speech."""

import shutil
import subprocess

import numpy as np
import pytest

from studies import media
from tests.media import m4a_silence, mp3_silence
from tests.speech import speak

SENTENCE = "Take the red tube and put it in the box."


@pytest.fixture
def speech_wav(tmp_path):
    return speak(SENTENCE, tmp_path / "speech.wav")


def _ffmpeg(*args):
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        pytest.skip("ffmpeg is not installed (apt-get install ffmpeg): it makes the test video")
    subprocess.run([ffmpeg, "-loglevel", "error", "-y", *args], check=True)


@pytest.fixture
def speech_video(tmp_path, speech_wav):
    """Return a small WebM video (VP8 and Opus) of a test pattern with the sentence spoken."""
    path = tmp_path / "speech.webm"
    _ffmpeg(
        "-f", "lavfi", "-i", "testsrc=size=96x64:rate=15", "-i", str(speech_wav), "-shortest",
        "-c:v", "libvpx", "-c:a", "libopus", str(path),
    )  # fmt: skip
    return path


def test_probe_reads_speech(speech_wav):
    info = media.probe(speech_wav)
    assert info.container == "wav"
    assert info.has_audio and not info.has_video
    assert info.audio_codec == "pcm_s16le" and info.video_codec is None
    assert 1.5 < info.duration < 5
    assert info.kind == "audio" and info.suffix == ".wav"


def test_probe_reads_an_open_file_as_its_path(speech_wav):
    with speech_wav.open("rb") as stream:
        assert media.probe(stream) == media.probe(speech_wav)


def test_probe_reads_a_video(speech_video):
    info = media.probe(speech_video)
    assert info.container == "webm" and info.kind == "video"
    assert (info.audio_codec, info.video_codec) == ("opus", "vp8")


def test_probe_reads_the_suites_silent_files(tmp_path):
    mp3 = tmp_path / "a.mp3"
    mp3.write_bytes(mp3_silence(1.2))
    m4a = tmp_path / "a.m4a"
    m4a.write_bytes(m4a_silence(0.5))
    assert media.probe(mp3).container == "mp3"
    assert media.probe(mp3).duration == pytest.approx(1.2, abs=0.03)
    assert media.probe(m4a).suffix == ".m4a"


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"not a recording at all, just text\n" * 20, "not a recording"),
        (b"", "not a recording"),
        # A playlist would make FFmpeg open the files it names: refused before it can.
        (b"#EXTM3U\n#EXTINF:1,\nfile:///etc/hostname\n", "recording"),
        (b"ffconcat version 1.0\nfile /etc/hostname\n", "recording"),
    ],
)
def test_probe_refuses_what_is_no_recording(tmp_path, content, reason):
    path = tmp_path / "upload.wav"
    path.write_bytes(content)
    with pytest.raises(media.MediaError, match=reason):
        media.probe(path)


def test_decode_audio_is_mono_float_at_the_rate(speech_wav):
    samples = media.decode_audio(speech_wav)
    assert samples.dtype == np.float32 and samples.ndim == 1
    assert len(samples) / 16000 == pytest.approx(media.probe(speech_wav).duration, abs=0.01)
    assert 0.05 < np.abs(samples).max() <= 1.0
    assert len(media.decode_audio(speech_wav, rate=8000)) == pytest.approx(len(samples) / 2, abs=2)


def test_decode_audio_of_a_video_without_sound_is_refused(tmp_path):
    path = tmp_path / "silent.webm"
    _ffmpeg(
        "-f", "lavfi", "-i", "testsrc=size=96x64:rate=15", "-t", "1", "-c:v", "libvpx", str(path)
    )
    with pytest.raises(media.MediaError, match="no audio track"):
        media.decode_audio(path)


@pytest.mark.parametrize("suffix", [".m4a", ".webm", ".ogg", ".wav", ".mp3"])
def test_cut_audio_ends_where_asked(tmp_path, speech_wav, suffix):
    out = tmp_path / f"prefix{suffix}"
    info = media.cut(speech_wav, out, end=1.25)
    assert info.kind == "audio"
    # Opus pads its last packet to 20 ms; the others end within a sample or an AAC frame.
    assert info.duration == pytest.approx(1.25, abs=0.025)
    samples = media.decode_audio(out)
    assert len(samples) / 16000 == pytest.approx(1.25, abs=0.03)


def test_cut_keeps_the_speech_it_ends_at(tmp_path, speech_wav):
    whole = media.decode_audio(speech_wav)
    media.cut(speech_wav, tmp_path / "p.wav", end=1.0)
    prefix = media.decode_audio(tmp_path / "p.wav")
    assert np.allclose(prefix[:15000], whole[:15000], atol=1e-3)


def test_cut_from_a_start(tmp_path, speech_wav):
    info = media.cut(speech_wav, tmp_path / "middle.wav", start=0.5, end=1.5)
    assert info.duration == pytest.approx(1.0, abs=0.001)


def test_cut_video_stays_video(tmp_path, speech_video):
    for suffix in (".webm", ".mp4"):
        info = media.cut(speech_video, tmp_path / f"prefix{suffix}", end=1.0)
        assert info.kind == "video" and info.has_audio
        assert info.duration == pytest.approx(1.0, abs=0.08)


@pytest.mark.parametrize(
    ("start", "end", "name", "reason"),
    [
        (0.0, 0.0, "p.wav", "must end after it starts"),
        (1.0, 0.5, "p.wav", "must end after it starts"),
        (-1.0, 0.5, "p.wav", "must end after it starts"),
        (0.0, 60.0, "p.wav", "cannot be cut at 60.000 s"),
        (0.0, 1.0, "p.txt", "not .txt"),
    ],
)
def test_cut_refuses_what_cannot_be_cut(tmp_path, speech_wav, start, end, name, reason):
    with pytest.raises(media.MediaError, match=reason):
        media.cut(speech_wav, tmp_path / name, start=start, end=end)
    assert not (tmp_path / name).exists()


def test_cut_of_a_video_into_audio_only_is_refused(tmp_path, speech_video):
    with pytest.raises(media.MediaError, match="a video is cut into"):
        media.cut(speech_video, tmp_path / "p.ogg", end=1.0)


def test_aac_rendition_of_opus(tmp_path, speech_video):
    ogg = tmp_path / "speech.ogg"
    media.cut(
        speech_video.with_name("speech.wav"), ogg, end=media.probe(speech_video).duration - 0.1
    )
    info = media.aac_rendition(ogg, tmp_path / "speech.m4a")
    assert (info.container, info.audio_codec, info.has_video) == ("mp4", "aac", False)
    assert info.duration == pytest.approx(media.probe(ogg).duration, abs=0.03)
    assert media.aac_rendition(speech_video, tmp_path / "video.m4a").kind == "audio"


def test_aac_rendition_wants_m4a(tmp_path, speech_wav):
    with pytest.raises(media.MediaError, match=r"written as \.m4a"):
        media.aac_rendition(speech_wav, tmp_path / "r.mp4")
