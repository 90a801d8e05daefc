"""Durations of stored utterance audio, used to judge whether a participant could have listened."""

from studies.audio import stored_audio_duration as audio_duration

__all__ = ["audio_duration"]
