"""Check utterance recordings by their content and read their duration (studies.media, PyAV)."""

import io
from pathlib import PurePosixPath

from studies.media import MediaError, probe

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
EBML_MAGIC = b"\x1a\x45\xdf\xa3"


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
    if suffix not in _KINDS:
        raise AudioError(f"{name}: audio must be one of {', '.join(sorted(AUDIO_TYPES))}")
    if len(data) > MAX_AUDIO_BYTES:
        raise AudioError(f"{name}: the file is larger than {MAX_AUDIO_BYTES // 2**20} MB")
    kind = audio_kind(data)
    if kind != _KINDS[suffix]:
        if kind is None:
            raise AudioError(f"{name}: the file's content is not {_KINDS[suffix]} audio")
        raise AudioError(f"{name}: the file's content is {kind} audio, not {_KINDS[suffix]}")
    try:
        # A browser's recording states no duration (WebM) or a wrong one (fragmented MP4):
        # probe then reads it from the packets' timestamps.
        info = probe(io.BytesIO(data))
    except MediaError as error:
        raise AudioError(
            f"{name}: the duration of this {suffix[1:].upper()} file cannot be read ({error}), "
            "so the survey could not tell whether a participant listened to the end"
        ) from None
    if not info.has_audio:
        raise AudioError(f"{name}: the file has no audio track")
    return info.duration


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
