"""The peaks of a monologue's recording, drawn by the builder's waveform view."""

import numpy as np
from django.core.cache import cache

from studies.media import decode_audio
from studies.models import Recording

# 8 kHz is plenty for a picture of speech and decodes twice as fast as the aligner's 16 kHz.
RATE = 8000
PEAKS_PER_SECOND = 100
# Peaks are stored as 0..255, the largest absolute sample of each slice, scaled to the loudest.
LEVELS = 255
CACHE_SECONDS = 7 * 24 * 3600


def peaks(samples: np.ndarray, *, rate: int = RATE, per_second: int = PEAKS_PER_SECOND) -> list:
    """Return the largest absolute sample of each 1/per_second slice, scaled to 0..LEVELS."""
    if samples.size == 0:
        return []
    width = max(1, round(rate / per_second))
    count = -(-samples.size // width)
    padded = np.zeros(count * width, dtype=np.float32)
    padded[: samples.size] = np.abs(samples)
    highest = padded.reshape(count, width).max(axis=1)
    loudest = float(highest.max())
    if loudest <= 0:
        return [0] * count
    return np.rint(highest / loudest * LEVELS).astype(int).tolist()


def recording_waveform(*, recording: Recording) -> dict:
    """Return the recording's duration and peaks, computed once per stored file."""
    key = f"waveform:{recording.pk}:{recording.file.name}"
    found = cache.get(key)
    if found is None:
        with recording.file.open("rb") as stream:
            samples = decode_audio(stream, rate=RATE)
        found = {
            "duration": recording.duration_seconds,
            "perSecond": PEAKS_PER_SECOND,
            "peaks": peaks(samples),
        }
        cache.set(key, found, CACHE_SECONDS)
    return found
