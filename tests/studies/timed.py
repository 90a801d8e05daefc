"""A monologue's recording with every word timed, written at test time (a tone, no aligner)."""

import io
import math
import re
import struct
import wave
from collections.abc import Callable

from django.core.files.base import ContentFile

from studies.models import Monologue, Recording, Utterance, Word

RATE = 16000


def tone_wav(seconds: float, *, hz: float = 220.0) -> bytes:
    """Return a mono 16-bit WAV of a quiet tone lasting seconds."""
    samples = round(seconds * RATE)
    frames = b"".join(
        struct.pack("<h", round(3000 * math.sin(2 * math.pi * hz * n / RATE)))
        for n in range(samples)
    )
    out = io.BytesIO()
    with wave.open(out, "wb") as file:
        file.setnchannels(1)
        file.setsampwidth(2)
        file.setframerate(RATE)
        file.writeframes(frames)
    return out.getvalue()


def timed_recording(
    monologue: Monologue,
    *,
    word_seconds: float = 0.25,
    pause: float = 0.3,
    video: Callable[[bytes], bytes] | None = None,
) -> Recording:
    """Store a recording of monologue whose words last word_seconds each, pause between utterances.

    With video, the tone is turned into a WebM video of that sound by video(wav).
    """
    # In place of the one it may have (the demo's are aligned when they are imported).
    Recording.objects.filter(monologue=monologue).delete()
    Word.objects.filter(utterance__monologue=monologue).delete()
    at, words = pause, []
    for utterance in monologue.utterances.order_by("order"):
        first = at
        for index, match in enumerate(re.finditer(r"\S+", utterance.text), start=1):
            words.append(
                Word(
                    utterance=utterance,
                    index=index,
                    text=match.group(),
                    char_start=match.start(),
                    char_end=match.end(),
                    start_seconds=round(at, 3),
                    end_seconds=round(at + word_seconds, 3),
                )
            )
            at += word_seconds
        Utterance.objects.filter(pk=utterance.pk).update(
            start_seconds=round(first, 3), end_seconds=round(at, 3)
        )
        at += pause
    Word.objects.bulk_create(words)
    recording = Recording(
        monologue=monologue,
        kind=Recording.VIDEO if video else Recording.AUDIO,
        duration_seconds=round(at, 3),
        status=Recording.Status.FINISHED,
        source=Recording.Source.ALIGNER,
    )
    sound = tone_wav(at)
    name, data = (
        (f"{monologue.slug}.webm", video(sound)) if video else (f"{monologue.slug}.wav", sound)
    )
    recording.file.save(name, ContentFile(data), save=False)
    recording.save()
    return recording
