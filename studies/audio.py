"""Check utterance recordings by their content and read their duration with mutagen."""

import io
import math
from pathlib import PurePosixPath

from mutagen.mp3 import MP3
from mutagen.mp4 import MP4
from mutagen.oggflac import OggFLAC
from mutagen.oggopus import OggOpus
from mutagen.oggvorbis import OggVorbis
from mutagen.wave import WAVE

# The formats an utterance's audio may have, by file name suffix, with the type the media view
# serves them as. WebM is not among them: mutagen cannot read a Matroska file's duration, and
# the survey needs every duration to tell whether a participant listened to the end.
AUDIO_TYPES = {
    ".ogg": "audio/ogg",
    ".oga": "audio/ogg",
    ".opus": "audio/ogg",
    ".mp3": "audio/mpeg",
    ".m4a": "audio/mp4",
    ".wav": "audio/wav",
}
_READERS = {
    ".ogg": (OggVorbis, OggOpus, OggFLAC),
    ".oga": (OggVorbis, OggOpus, OggFLAC),
    ".opus": (OggOpus,),
    ".mp3": (MP3,),
    ".m4a": (MP4,),
    ".wav": (WAVE,),
}
MAX_AUDIO_BYTES = 50 * 1024 * 1024


class AudioError(ValueError):
    """The file is not a recording whose duration can be read; the message says why."""


def audio_duration(data: bytes, name: str = "audio") -> float:
    """Return the duration in seconds of an accepted audio file, or raise AudioError."""
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in _READERS:
        raise AudioError(f"{name}: audio must be one of {', '.join(sorted(AUDIO_TYPES))}")
    if len(data) > MAX_AUDIO_BYTES:
        raise AudioError(f"{name}: the file is larger than {MAX_AUDIO_BYTES // 2**20} MB")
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
