"""Where a prefix ends in a monologue's recording, and its rendition cut to end exactly there."""

import hashlib
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from django.core.files.base import File

from studies.media import MediaInfo, cut
from studies.models import Monologue, Word
from studies.steps import Step

# Cut renditions are the survey's, handed out per participant: the media view serves none.
PREFIX_FOLDER = "prefixes"
# What a rendition is served as, by its suffix.
RENDITION_TYPES = {".m4a": "audio/mp4", ".mp4": "video/mp4"}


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
        """Return the recording's own suffix, as its stored name has it."""
        return PurePosixPath(self.file.name).suffix.lower()

    @property
    def rendition_suffix(self) -> str:
        """Return what the cut is written as: AAC audio or H.264 video, which every browser plays."""
        return ".mp4" if self.kind == "video" else ".m4a"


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
    last = (
        Word.objects.filter(utterance_id=step.utterance_id, char_start__lt=step.end)
        .order_by("-index")
        .values_list("end_seconds", flat=True)
        .first()
    )
    return float(last) if last is not None else None


def cuts_prefixes(monologue: Monologue, steps: list[Step]) -> bool:
    """Return whether the monologue's prefixes are cut from its recording.

    They are where a probe point lies inside an utterance (no utterance file ends there) or
    the monologue has no utterance files; otherwise its utterance files are played one after
    another, as they always were, each ending exactly where its step does.
    """
    if monologue_recording(monologue) is None:
        return False
    inner = any(not step.ends_utterance for step in steps)
    return inner or not monologue.utterances.exclude(audio="").exists()


def prefix_source(monologue: Monologue, steps: list[Step], number: int) -> PrefixSource | None:
    """Return what prefix number of monologue (of steps) is cut from, or None when it is not cut."""
    # A cell left from steps since removed (a researcher's test run in it) has nothing to cut.
    if not 1 <= number <= len(steps) or not cuts_prefixes(monologue, steps):
        return None
    end = step_end_seconds(monologue, steps[number - 1])
    if end is None:
        return None
    recording = monologue.recording
    return PrefixSource(file=recording.file, end=end, kind=recording.kind)


def prefix_cut(source: PrefixSource) -> tuple[File, MediaInfo]:
    """Return the rendition of source's prefix as an open file to store, and what it holds.

    The recording is read through its storage (a folder or S3) into a temporary file and cut by
    the media library to end at source.end.
    """
    folder = Path(tempfile.mkdtemp(prefix="givenness-prefix-"))
    try:
        original = folder / f"recording{source.suffix}"
        with source.file.open("rb") as stored, original.open("wb") as local:
            shutil.copyfileobj(stored, local)
        target = folder / f"prefix{source.rendition_suffix}"
        info = cut(original, target, end=source.end)
        # Opened before the folder goes: on POSIX the handle keeps the cut readable.
        return File(target.open("rb"), name=target.name), info
    finally:
        shutil.rmtree(folder, ignore_errors=True)
