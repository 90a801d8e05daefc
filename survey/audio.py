"""Durations of utterance audio files, used to judge whether a participant could have listened."""

import struct
import wave
from typing import BinaryIO

OGG_TAIL_BYTES = 65536


def ogg_duration(stream: BinaryIO) -> float | None:
    """Return the duration in seconds of an Ogg Vorbis or Opus stream, or None if unreadable."""
    head = stream.read(4096)
    if not head.startswith(b"OggS"):
        return None
    vorbis = head.find(b"\x01vorbis")
    opus = head.find(b"OpusHead")
    if vorbis >= 0:
        rate = struct.unpack_from("<I", head, vorbis + 12)[0]
        pre_skip = 0
    elif opus >= 0:
        pre_skip = struct.unpack_from("<H", head, opus + 10)[0]
        rate = 48000  # Opus granule positions always count 48 kHz samples.
    else:
        return None
    stream.seek(0, 2)
    size = stream.tell()
    stream.seek(max(0, size - OGG_TAIL_BYTES))
    tail = stream.read()
    last = tail.rfind(b"OggS")
    if last < 0 or last + 14 > len(tail) or rate <= 0:
        return None
    granule = struct.unpack_from("<q", tail, last + 6)[0]
    if granule < 0:
        return None
    return max(0.0, (granule - pre_skip) / rate)


def wav_duration(stream: BinaryIO) -> float | None:
    """Return the duration in seconds of a WAV stream, or None if unreadable."""
    try:
        with wave.open(stream) as wav:
            return wav.getnframes() / wav.getframerate()
    except (wave.Error, EOFError, ZeroDivisionError):
        return None


def audio_duration(field_file) -> float | None:
    """Return the duration of a stored audio file (Ogg or WAV), or None if it is not known."""
    if not field_file:
        return None
    name = field_file.name.lower()
    try:
        with field_file.open("rb") as stream:
            if name.endswith((".ogg", ".oga", ".opus")):
                return ogg_duration(stream)
            if name.endswith(".wav"):
                return wav_duration(stream)
    except OSError:
        return None
    return None
