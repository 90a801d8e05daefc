"""One recording for a demo monologue: its utterance files joined with pauses, aligned at seed time."""

import io
import tempfile
import wave
from pathlib import Path

import numpy as np
from django.core.files.base import ContentFile

from studies import media
from studies.alignment import recording_align_execute, recording_set
from studies.lexicon import lexicon_entry_set
from studies.models import LexiconEntry, Monologue, Recording, Study
from studies.steps import study_steps

RATE = 22050  # espeak-ng's, which spoke the demo's utterances
PAUSE_SECONDS = 0.6
# Words of the demo studies that the aligner's dictionary lacks, by study slug (ARPAbet).
DEMO_LEXICON = {"tea-kitchen": {"teabag": "T IY1 B AE2 G"}}


def joined_utterances(monologue: Monologue, *, pause: float = PAUSE_SECONDS) -> bytes:
    """Return the monologue's utterance files one after another, pause between, as a WAV."""
    silence = np.zeros(round(pause * RATE), dtype=np.float32)
    parts = [silence]
    with tempfile.TemporaryDirectory(prefix="givenness-demo-") as folder:
        for utterance in monologue.utterances.order_by("order"):
            path = Path(folder) / f"u{utterance.order}{Path(utterance.audio.name).suffix}"
            with utterance.audio.open("rb") as stored:
                path.write_bytes(stored.read())
            parts += [media.decode_audio(path, rate=RATE), silence]
    samples = np.clip(np.concatenate(parts), -1.0, 1.0)
    out = io.BytesIO()
    with wave.open(out, "wb") as file:
        file.setnchannels(1)
        file.setsampwidth(2)
        file.setframerate(RATE)
        file.writeframes((samples * 32767).astype("<i2").tobytes())
    return out.getvalue()


def demo_recordings_make(*, study: Study) -> list[Recording]:
    """Give every monologue of study with a probe point inside an utterance its one recording.

    Such a prefix ends where no utterance file does: it is cut from the recording, which is
    joined from the utterance files and aligned here, so that the demo is ready at once.
    """
    for word, pronunciation in DEMO_LEXICON.get(study.slug, {}).items():
        if not LexiconEntry.objects.filter(study=study, word=word).exists():
            lexicon_entry_set(study=study, word=word, pronunciation=pronunciation)
    made = []
    for slug, steps in study_steps(study=study).items():
        monologue = study.monologues.get(slug=slug)
        if (
            all(s.ends_utterance for s in steps)
            or Recording.objects.filter(monologue=monologue).exists()
        ):
            continue
        data = ContentFile(joined_utterances(monologue), name=f"{slug}.wav")
        recording = recording_set(monologue=monologue, upload=data)
        made.append(recording_align_execute(recording_id=recording.pk))
    return made
