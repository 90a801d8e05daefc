"""A monologue with a recording and timed words, as alignment leaves it, for the tests."""

import io
import math
import re
import wave

from django.core.files.base import ContentFile

from studies.models import Monologue, Recording, Study, Utterance, Word
from tests.factories import StudyFactory

RATE = 8000
WORD = re.compile(r"[\w'\u2019-]+")  # letters, digits, apostrophes, hyphens


def tone_bursts(spans: list[tuple[float, float]], duration: float) -> bytes:
    """Return a WAV file of duration seconds, a 220 Hz tone within each (start, end) span."""
    samples = bytearray(2 * round(duration * RATE))
    for start, end in spans:
        for n in range(round(start * RATE), min(round(end * RATE), len(samples) // 2)):
            value = round(12000 * math.sin(2 * math.pi * 220 * n / RATE))
            samples[2 * n : 2 * n + 2] = value.to_bytes(2, "little", signed=True)
    out = io.BytesIO()
    with wave.open(out, "wb") as sink:
        sink.setnchannels(1)
        sink.setsampwidth(2)
        sink.setframerate(RATE)
        sink.writeframes(bytes(samples))
    return out.getvalue()


def timed_monologue(
    utterances: list[tuple[str, list[tuple[float, float]]]],
    *,
    study: Study | None = None,
    slug: str = "m1",
    duration: float | None = None,
) -> Monologue:
    """Make a monologue whose utterances' words are timed as given, with a matching recording."""
    study = study or StudyFactory(status=Study.DRAFT)
    order = study.monologues.count() + 1
    monologue = Monologue.objects.create(
        study=study, slug=slug, title=f"Monologue {order}", order=order
    )
    spans = []
    for number, (text, times) in enumerate(utterances, start=1):
        utterance = Utterance.objects.create(monologue=monologue, order=number, text=text)
        found = list(WORD.finditer(text))
        assert len(found) == len(times), f"{len(found)} words, {len(times)} times: {text!r}"
        for index, (match, (start, end)) in enumerate(zip(found, times, strict=True), start=1):
            Word.objects.create(
                utterance=utterance,
                index=index,
                text=match.group(),
                char_start=match.start(),
                char_end=match.end(),
                start_seconds=start,
                end_seconds=end,
            )
        Utterance.objects.filter(pk=utterance.pk).update(
            start_seconds=times[0][0], end_seconds=times[-1][1]
        )
        spans.extend(times)
    duration = duration or spans[-1][1] + 0.5
    recording = Recording(
        monologue=monologue,
        kind=Recording.AUDIO,
        duration_seconds=duration,
        status=Recording.Status.FINISHED,
        source=Recording.Source.ALIGNER,
    )
    recording.file.save(f"{slug}.wav", ContentFile(tone_bursts(spans, duration)), save=False)
    recording.save()
    return monologue


# Two utterances: the words of each touch, a pause of 0.6 s between the utterances.
TWO_UTTERANCES = [
    ("Take the tube.", [(0.3, 0.6), (0.6, 0.8), (0.8, 1.3)]),
    ("Now insert it.", [(1.9, 2.2), (2.2, 2.7), (2.75, 3.0)]),
]
