"""Check utterance recordings by their content and read their duration (mutagen; EBML for WebM)."""

import io
import math
from pathlib import PurePosixPath

from mutagen.mp3 import MP3
from mutagen.mp4 import MP4
from mutagen.oggflac import OggFLAC
from mutagen.oggopus import OggOpus
from mutagen.oggvorbis import OggVorbis
from mutagen.wave import WAVE

from studies.mp4 import Mp4Error, fragmented_mp4_duration
from studies.webm import EBML_MAGIC, WebmError, webm_duration

# The formats an utterance's audio may have, by file name suffix, with the type the media view
# serves them as. The survey needs every duration, to tell whether a participant listened to
# the end.
AUDIO_TYPES = {
    ".ogg": "audio/ogg",
    ".oga": "audio/ogg",
    ".opus": "audio/ogg",
    ".mp3": "audio/mpeg",
    ".m4a": "audio/mp4",
    ".wav": "audio/wav",
    ".webm": "audio/webm",
}
_READERS = {
    ".ogg": (OggVorbis, OggOpus, OggFLAC),
    ".oga": (OggVorbis, OggOpus, OggFLAC),
    ".opus": (OggOpus,),
    ".mp3": (MP3,),
    ".m4a": (MP4,),
    ".wav": (WAVE,),
    ".webm": (),  # mutagen reads no Matroska: studies.webm does
}
# What each container's first bytes are, so that a file is judged by its content, not its name.
_KINDS = {
    ".ogg": "Ogg",
    ".oga": "Ogg",
    ".opus": "Ogg",
    ".mp3": "MP3",
    ".m4a": "MP4",
    ".wav": "WAV",
    ".webm": "WebM",
}
# The suffix an upload is stored under, by its content.
KIND_SUFFIXES = {"Ogg": ".ogg", "MP3": ".mp3", "MP4": ".m4a", "WAV": ".wav", "WebM": ".webm"}
# Safari and iOS play none of these reliably (Ogg not at all, WebM recordings not everywhere).
NOT_UNIVERSAL = {"Ogg", "WebM"}
MAX_AUDIO_BYTES = 50 * 1024 * 1024


class AudioError(ValueError):
    """The file is not a recording whose duration can be read; the message says why."""


def audio_kind(data: bytes) -> str | None:
    """Return the container ("Ogg", "MP3", "MP4", "WAV", "WebM") the bytes start as, or None."""
    if data.startswith(b"OggS"):
        return "Ogg"
    if data.startswith(b"RIFF") and data[8:12] == b"WAVE":
        return "WAV"
    if data[4:8] == b"ftyp":
        return "MP4"
    if data.startswith(EBML_MAGIC):
        return "WebM"
    if data.startswith(b"ID3") or (len(data) > 1 and data[0] == 0xFF and data[1] & 0xE0 == 0xE0):
        return "MP3"
    return None


def audio_duration(data: bytes, name: str = "audio") -> float:
    """Return the duration in seconds of an accepted audio file, or raise AudioError."""
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in _READERS:
        raise AudioError(f"{name}: audio must be one of {', '.join(sorted(AUDIO_TYPES))}")
    if len(data) > MAX_AUDIO_BYTES:
        raise AudioError(f"{name}: the file is larger than {MAX_AUDIO_BYTES // 2**20} MB")
    kind = audio_kind(data)
    if kind != _KINDS[suffix]:
        if kind is None:
            raise AudioError(f"{name}: the file's content is not {_KINDS[suffix]} audio")
        raise AudioError(f"{name}: the file's content is {kind} audio, not {_KINDS[suffix]}")
    if kind == "WebM":
        try:
            return webm_duration(data)
        except WebmError as error:
            raise AudioError(
                f"{name}: the duration of this WEBM file cannot be read ({error}), so the survey "
                "could not tell whether a participant listened to the end"
            ) from None
    if kind == "MP4":
        # Recorded in a browser, an MP4 is fragmented: its header states no real duration.
        try:
            seconds = fragmented_mp4_duration(data)
        except Mp4Error as error:
            raise AudioError(
                f"{name}: the duration of this M4A file cannot be read ({error}), so the survey "
                "could not tell whether a participant listened to the end"
            ) from None
        if seconds is not None and math.isfinite(seconds) and seconds > 0:
            return seconds
    for reader in _READERS[suffix]:
        try:
            seconds = reader(io.BytesIO(data)).info.length
        except Exception:  # a damaged file may raise more than MutagenError
            continue
        if seconds and math.isfinite(seconds) and seconds > 0:
            return float(seconds)
    raise AudioError(
        f"{name}: the duration of this {suffix[1:].upper()} file cannot be read, so the survey "
        "could not tell whether a participant listened to the end"
    )


def stored_audio_duration(field_file) -> float | None:
    """Return the duration in seconds of a stored audio file, or None if there is none to read."""
    if not field_file:
        return None
    try:
        with field_file.open("rb") as stream:
            return audio_duration(stream.read(MAX_AUDIO_BYTES + 1), field_file.name)
    except (OSError, AudioError):
        # Uploads and imports refuse unreadable audio; only a file stored before they did is here.
        return None


def audio_kind_of_name(name: str) -> str | None:
    """Return the container a stored file holds, by the suffix its content gave it."""
    return _KINDS.get(PurePosixPath(name).suffix.lower())


def audio_sources(audio, universal) -> list[dict[str, str]]:
    """Return an utterance's stored audio as <source> entries: the original, then its rendition."""
    sources = []
    for field_file in (audio, universal):
        if field_file:
            suffix = PurePosixPath(field_file.name).suffix.lower()
            sources.append({"url": field_file.url, "type": AUDIO_TYPES.get(suffix, "")})
    return sources
