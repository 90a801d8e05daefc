"""Durations of stored utterance audio, used to judge whether a participant could have listened."""

from studies.audio import MAX_AUDIO_BYTES, AudioError
from studies.audio import audio_duration as recording_duration


def audio_duration(field_file) -> float | None:
    """Return the duration in seconds of a stored audio file, or None if there is none to read."""
    if not field_file:
        return None
    try:
        with field_file.open("rb") as stream:
            return recording_duration(stream.read(MAX_AUDIO_BYTES + 1), field_file.name)
    except (OSError, AudioError):
        # Uploads and imports refuse unreadable audio; only a file stored before they did is here.
        return None
