"""Where a prefix ends in a monologue's recording, and its rendition cut to end exactly there."""

import hashlib
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from django.core.files.base import File

from studies.models import Monologue
from studies.steps import Step

# Cut renditions are the survey's, handed out per participant: the media view serves none.
PREFIX_FOLDER = "prefixes"


@dataclass(frozen=True)
class PrefixSource:
    """The recording a prefix is cut from, and the second at which it ends."""

    file: object  # the recording's FieldFile
    end: float
    kind: str  # "audio" or "video"

    @property
    def key(self) -> str:
        """Return what identifies the cut: the recording's stored name and the end, to the ms."""
        text = f"{self.file.name}|{self.end:.3f}|{self.kind}"
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def suffix(self) -> str:
        return PurePosixPath(self.file.name).suffix.lower()


def monologue_recording(monologue: Monologue):
    """Return the monologue's one recording with a file, or None (per-utterance files)."""
    # The reverse one-to-one raises (an AttributeError) when there is none.
    recording = getattr(monologue, "recording", None)
    return recording if recording is not None and recording.file else None


def step_end_seconds(monologue: Monologue, step: Step) -> float | None:
    """Return when step ends in the monologue's recording: its last word's end, or None.

    None when the monologue has no recording or the step's last word has no time yet.
    """
    if monologue_recording(monologue) is None:
        return None
    # The step's last word is the last one that starts before the cut (a word's offsets
    # may leave out the punctuation a probe point follows).
    from studies.models import Word

    last = (
        Word.objects.filter(utterance_id=step.utterance_id, char_start__lt=step.end)
        .order_by("-index")
        .values_list("end_seconds", flat=True)
        .first()
    )
    return float(last) if last is not None else None


def prefix_source(monologue: Monologue, step: Step) -> PrefixSource | None:
    """Return what the prefix ending with step is cut from, or None when it is not cut."""
    recording = monologue_recording(monologue)
    if recording is None:
        return None
    end = step_end_seconds(monologue, step)
    if end is None:
        return None
    return PrefixSource(file=recording.file, end=end, kind=recording.kind)


def prefix_cut(source: PrefixSource) -> tuple[File, float]:
    """Return the rendition of source's prefix as a file to store, and its duration in seconds.

    The recording is read through its storage (a folder or S3) into a temporary file, cut by
    the media library to end at source.end, and the cut is handed back open.
    """
    from studies.media import cut

    folder = Path(tempfile.mkdtemp(prefix="givenness-prefix-"))
    try:
        original = folder / f"recording{source.suffix}"
        with source.file.open("rb") as stored, original.open("wb") as local:
            shutil.copyfileobj(stored, local)
        target = folder / f"prefix{source.suffix}"
        info = cut(original, target, end=source.end)
        return File(open(target, "rb"), name=target.name), info.duration
    finally:
        # The open handle keeps the cut readable on POSIX until the caller closes it.
        shutil.rmtree(folder, ignore_errors=True)
