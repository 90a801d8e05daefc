"""A monologue's recording, its words and when they are spoken: storing, aligning, correcting."""

import logging
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from django.core.files import File
from django.db import transaction
from django.db.models import Max, Min
from django.urls import reverse
from django.utils import timezone
from django_tasks import task

from studies import aligner, media
from studies.computations import (
    STALLED_WHY,
    computation_claim,
    computation_heartbeat,
    computation_status,
    progress_writer,
    stalled,
)
from studies.models import LexiconEntry, Monologue, Recording, Study, Utterance, Word
from studies.pronunciations import pronunciations_of
from studies.protection import material_change_record, material_check
from studies.transcript import tokenise

MAX_RECORDING_BYTES = 500 * 1024 * 1024
# Alignment keeps every frame's best paths in memory: an hour-long take is cut first.
MAX_RECORDING_SECONDS = 30 * 60
# What a monologue's recording may be: audio in the formats utterances take, or video in the
# ones browsers play (and Safari records: MP4, QuickTime).
AUDIO_CONTAINERS = {"wav", "mp3", "ogg", "mp4", "webm", "mov"}
VIDEO_CONTAINERS = {"mp4", "webm", "mov"}
_WORD_CHARS = Word._meta.get_field("text").max_length
CHUNK = 1024 * 1024

logger = logging.getLogger(__name__)


class RecordingRefused(ValueError):
    """The upload is not a recording a monologue can have; the message says why."""


@dataclass(frozen=True)
class WordTime:
    """A word's start and end in seconds, as an alignment or an imported file gives them."""

    start: float
    end: float


def monologue_tokens(monologue: Monologue) -> list[tuple[Utterance, int, object]]:
    """Return every word of the monologue's utterances in order: (utterance, 1-based index, token)."""
    rows = []
    for utterance in monologue.utterances.order_by("order"):
        for index, token in enumerate(tokenise(utterance.text), start=1):
            rows.append((utterance, index, token))
    return rows


def _words_current(monologue: Monologue) -> list[Word]:
    """Make the monologue's Word rows match its texts; return them in order.

    A word whose utterance, place and text are unchanged keeps its row, so its times and
    corrections stay; the others are written afresh, without times.
    """
    tokens = monologue_tokens(monologue)
    existing = {
        (w.utterance_id, w.index): w
        for w in Word.objects.filter(utterance__monologue=monologue).select_for_update()
    }
    wanted = {(u.pk, index) for u, index, _ in tokens}
    Word.objects.filter(pk__in=[w.pk for key, w in existing.items() if key not in wanted]).delete()
    words: list[Word] = []
    changed, new = [], []
    for utterance, index, token in tokens:
        text = token.text[:_WORD_CHARS]
        word = existing.get((utterance.pk, index))
        if word is None or (word.text, word.char_start, word.char_end) != (
            text,
            token.start,
            token.end,
        ):
            if word is not None:
                changed.append(word.pk)
            word = Word(
                utterance=utterance,
                index=index,
                text=text,
                char_start=token.start,
                char_end=token.end,
            )
            new.append(word)
        words.append(word)
    # In bulk: a long take has thousands of words.
    Word.objects.filter(pk__in=changed).delete()
    Word.objects.bulk_create(new, batch_size=500)
    return words


def words_sync(*, monologue: Monologue) -> list[Word]:
    """Write the monologue's words from its utterances' texts, keeping unchanged words' times."""
    with transaction.atomic():
        return _words_current(monologue)


def utterance_times_update(*, utterances: Sequence[Utterance]) -> None:
    """Set each utterance's start and end to its first and last timed word's (none: empty)."""
    for utterance in utterances:
        bounds = utterance.words.filter(start_seconds__isnull=False).aggregate(
            start=Min("start_seconds"), end=Max("end_seconds")
        )
        Utterance.objects.filter(pk=utterance.pk).update(
            start_seconds=bounds["start"], end_seconds=bounds["end"]
        )


def monologue_lexicon(study: Study) -> dict[str, str]:
    """Return the study's lexicon: word -> ARPAbet pronunciation."""
    return dict(LexiconEntry.objects.filter(study=study).values_list("word", "pronunciation"))


def monologue_unknown_words(monologue: Monologue, lexicon: dict[str, str]) -> list[str]:
    """Return the spellings of the monologue's words that nothing pronounces, in text order."""
    seen: dict[str, None] = {}
    for _, _, token in monologue_tokens(monologue):
        if not pronunciations_of(token.text, lexicon):
            seen.setdefault(token.spelling, None)
    return list(seen)


def recording_probe(upload: File) -> media.MediaInfo:
    """Return what an uploaded recording holds, or raise RecordingRefused saying why it is not one."""
    if upload.size is not None and upload.size > MAX_RECORDING_BYTES:
        raise RecordingRefused(
            f"{upload.name}: the file is larger than {MAX_RECORDING_BYTES // 2**20} MB"
        )
    try:
        path = upload.temporary_file_path()
    except AttributeError:
        path = None
    try:
        info = media.probe(path or upload)
    except media.MediaError as error:
        raise RecordingRefused(f"{upload.name}: {error}") from None
    if not info.has_audio:
        raise RecordingRefused(f"{upload.name}: the file has no audio track to align")
    allowed = VIDEO_CONTAINERS if info.has_video else AUDIO_CONTAINERS
    if info.container not in allowed:
        kinds = "MP4, WebM or MOV video" if info.has_video else "WAV, MP3, Ogg, M4A or WebM audio"
        raise RecordingRefused(
            f"{upload.name}: the content is {info.container} {info.kind}; a monologue's "
            f"recording is {kinds}"
        )
    if info.duration > MAX_RECORDING_SECONDS:
        raise RecordingRefused(
            f"{upload.name}: the recording lasts {info.duration / 60:.0f} minutes; at most "
            f"{MAX_RECORDING_SECONDS // 60} minutes are aligned (cut it into monologues)"
        )
    return info


@transaction.atomic
def recording_set(
    *, monologue: Monologue, upload: File, user=None, align: bool = True, log: bool = True
) -> Recording:
    """Store upload as the monologue's recording (checked by content), replacing any, and queue
    its alignment (align False: the caller imports its timing at once; log False: an import,
    which the study's change log does not list). Raise RecordingRefused for a file that is not
    such a recording."""
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="monologue_recording", target=monologue)
    info = recording_probe(upload)
    old = Recording.objects.filter(monologue=monologue).first()
    if old is not None:
        old_name = old.file.name
        old.delete()
        transaction.on_commit(lambda: old.file.storage.delete(old_name))
    # A new take has its own timing: the old one's hand corrections no longer hold.
    words = _words_current(monologue)
    Word.objects.filter(pk__in=[w.pk for w in words]).update(
        start_seconds=None, end_seconds=None, start_corrected=False, end_corrected=False
    )
    monologue.utterances.update(start_seconds=None, end_seconds=None)
    recording = Recording(
        monologue=monologue,
        kind=info.kind,
        duration_seconds=info.duration,
        created_by=user if user is not None and user.is_authenticated else None,
        progress_at=timezone.now(),
    )
    upload.seek(0)
    recording.file.save(f"{monologue.slug}{info.suffix}", upload, save=False)
    recording.save()
    if log:
        material_change_record(
            study=study,
            user=user,
            what=f"Set the recording of {monologue.slug} ({info.kind}, {info.duration:.1f} s)",
        )
    if align:
        _enqueue(recording)
    return recording


def _enqueue(recording: Recording) -> None:
    # In the caller's transaction, as imports are queued: a worker never sees the row without
    # its task, nor the task without the row.
    result = recording_align_task.enqueue(recording.pk)
    Recording.objects.filter(pk=recording.pk).update(task_id=result.id)


@transaction.atomic
def recording_align_queue(*, recording: Recording, user=None, log: bool = True) -> Recording:
    """Queue the recording's alignment again (after a transcript or lexicon change)."""
    Recording.objects.filter(pk=recording.pk).update(
        status=Recording.Status.QUEUED,
        error="",
        worker="",
        heartbeat_at=None,
        progress_stage="",
        progress_done=0,
        progress_total=0,
        progress_at=timezone.now(),
    )
    _enqueue(recording)
    if log:
        material_change_record(
            study=recording.monologue.study,
            user=user,
            what=f"Queued the alignment of {recording.monologue.slug}",
        )
    recording.refresh_from_db()
    return recording


def recording_transcript_changed(*, monologue: Monologue, user=None) -> None:
    """Align the monologue's recording again after its transcript changed (the edit is logged)."""
    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is not None and not recording.is_pending:
        recording_align_queue(recording=recording, user=user, log=False)


@transaction.atomic
def recording_remove(*, monologue: Monologue, user=None) -> None:
    """Remove the monologue's recording and the times of its words."""
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="monologue_recording", target=monologue)
    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is None:
        return
    name = recording.file.name
    recording.delete()
    transaction.on_commit(lambda: recording.file.storage.delete(name))
    Word.objects.filter(utterance__monologue=monologue).update(
        start_seconds=None, end_seconds=None, start_corrected=False, end_corrected=False
    )
    monologue.utterances.update(start_seconds=None, end_seconds=None)
    material_change_record(
        study=study, user=user, what=f"Removed the recording of {monologue.slug}"
    )


def _phone_counts(words: Sequence[Word], lexicon: dict[str, str]) -> list[int]:
    return [len((pronunciations_of(w.text, lexicon) or ("",))[0].split()) for w in words]


def alignment_compute(
    recording: Recording, path: Path, progress: Callable[[int, int, str], None] | None = None
) -> tuple[list[Word], aligner.Alignment, list[dict]]:
    """Return the monologue's words, their alignment to the recording at path and its problems."""
    monologue = recording.monologue
    lexicon = monologue_lexicon(monologue.study)
    words = words_sync(monologue=monologue)
    samples = media.decode_audio(path, rate=aligner.RATE)
    result = aligner.align(samples, [w.text for w in words], lexicon=lexicon, progress=progress)
    problems = aligner.fit_problems(result, samples, _phone_counts(words, lexicon))
    return words, result, [p.as_dict() for p in problems]


@transaction.atomic
def word_times_store(
    *,
    monologue: Monologue,
    times: Sequence[WordTime | None],
    keep_corrections: bool = True,
) -> list[Word]:
    """Write each word's times (in monologue order) and its utterance's; corrected boundaries
    stay unless keep_corrections is False (an imported file replaces everything)."""
    words = _words_current(monologue)
    if len(times) != len(words):
        raise ValueError(f"{len(times)} times for the {len(words)} words of {monologue.title}")
    for word, timed in zip(words, times, strict=True):
        start = timed.start if timed is not None else None
        end = timed.end if timed is not None else None
        if keep_corrections and word.start_corrected:
            start = word.start_seconds
        if keep_corrections and word.end_corrected:
            end = word.end_seconds
        if start is not None and end is not None and end < start:
            # A kept correction and a new time on its other side crossed: the correction wins.
            start, end = (start, start) if word.start_corrected else (end, end)
        if start is None or end is None:
            start = end = None
        word.start_seconds, word.end_seconds = start, end
        if not keep_corrections or start is None:
            word.start_corrected = word.end_corrected = False
    Word.objects.bulk_update(
        words,
        ["start_seconds", "end_seconds", "start_corrected", "end_corrected"],
        batch_size=500,
    )
    utterance_times_update(utterances=list(monologue.utterances.all()))
    return list(
        Word.objects.filter(utterance__monologue=monologue).order_by("utterance__order", "index")
    )


def recording_align_execute(*, recording_id: int) -> Recording:
    """Align queued recording recording_id to its monologue's transcript and store the times.

    A recording another worker took, or one not queued, is returned as it is. A failure is
    stored as the recording's error; the words then keep no times from it.
    """
    claimed = computation_claim(Recording, recording_id)
    recording = Recording.objects.select_related("monologue__study").get(pk=recording_id)
    if not claimed:
        return recording
    began = time.monotonic()
    fields: dict = {}
    try:
        with (
            computation_heartbeat(Recording, recording_id),
            tempfile.TemporaryDirectory(prefix="givenness-align-") as folder,
        ):
            path = Path(folder) / f"recording{Path(recording.file.name).suffix}"
            with recording.file.open("rb") as source, path.open("wb") as sink:
                for chunk in iter(lambda: source.read(CHUNK), b""):
                    sink.write(chunk)
            _, result, problems = alignment_compute(
                recording, path, progress_writer(Recording, recording_id)
            )
        times = [WordTime(t.start, t.end) if t is not None else None for t in result.words]
        word_times_store(monologue=recording.monologue, times=times)
        fields = {
            "status": Recording.Status.FINISHED,
            "source": Recording.Source.ALIGNER,
            "beam": result.beam,
            "score": result.score,
            "problems": problems,
            "error": "",
            "aligned_at": timezone.now(),
        }
    except (aligner.AlignmentError, media.MediaError) as error:
        fields = {"status": Recording.Status.FAILED, "error": str(error), "problems": []}
    except Exception as error:
        logger.exception(
            "Alignment of recording #%s stopped with an unexpected error", recording_id
        )
        fields = {
            "status": Recording.Status.FAILED,
            "error": f"The alignment stopped with an unexpected error ({type(error).__name__}); "
            "the server's log has the details.",
            "problems": [],
        }
    Recording.objects.filter(pk=recording_id).update(
        **fields,
        duration_ms=round(1000 * (time.monotonic() - began)),
        progress_at=timezone.now(),
    )
    recording.refresh_from_db()
    return recording


@task()
def recording_align_task(recording_id: int) -> str:
    """Align queued recording recording_id in a worker; return the status it ends in."""
    return recording_align_execute(recording_id=recording_id).status


def recordings_stalled_fail() -> int:
    """Mark failed every alignment left running by a worker that is gone."""
    return Recording.objects.filter(stalled()).update(
        status=Recording.Status.FAILED,
        error=f"The alignment {STALLED_WHY} Align it again to retry.",
        progress_at=timezone.now(),
    )


def _intervals(monologue: Monologue):
    from studies.timing_files import Interval

    words = list(
        Word.objects.filter(utterance__monologue=monologue, start_seconds__isnull=False)
        .select_related("utterance")
        .order_by("utterance__order", "index")
    )
    utterances = monologue.utterances.filter(start_seconds__isnull=False).order_by("order")
    return (
        [Interval(w.start_seconds, w.end_seconds, w.text) for w in words],
        [Interval(u.start_seconds, u.end_seconds, u.text) for u in utterances],
    )


def timing_export(*, monologue: Monologue, kind: str) -> tuple[bytes, str]:
    """Return the monologue's timing as a TextGrid or .eaf file's bytes, and its file name."""
    from studies import timing_files

    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is None:
        raise ValueError(f"{monologue.title} has no recording, so its words have no times.")
    words, utterances = _intervals(monologue)
    suffix = timing_files.FORMATS[kind]
    with tempfile.TemporaryDirectory(prefix="givenness-timing-") as folder:
        path = Path(folder) / f"timing{suffix}"
        if kind == "textgrid":
            timing_files.textgrid_write(
                path, words=words, utterances=utterances, duration=recording.duration_seconds
            )
        else:
            media_name = Path(recording.file.name).name
            media_type = f"{recording.kind}/{Path(media_name).suffix.lstrip('.')}"
            timing_files.eaf_write(
                path, words=words, utterances=utterances, media_name=media_name,
                media_type=media_type,
            )  # fmt: skip
        return path.read_bytes(), f"{monologue.study.slug}-{monologue.slug}{suffix}"


@transaction.atomic
def timing_import(
    *, monologue: Monologue, data: bytes, name: str, user=None, log: bool = True
) -> Recording:
    """Replace the monologue's alignment with the times of a TextGrid or .eaf file.

    Raise TimingRefused (studies.timing_files) naming what is wrong; nothing is written then.
    """
    from studies.timing_files import TimingRefused, timing_read

    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="monologue_recording", target=monologue)
    recording = Recording.objects.select_for_update().filter(monologue=monologue).first()
    if recording is None:
        raise TimingRefused(f"{monologue.title} has no recording: upload it first.")
    texts = [token.text for _, _, token in monologue_tokens(monologue)]
    times = timing_read(data=data, name=name, words=texts, duration=recording.duration_seconds)
    word_times_store(
        monologue=monologue,
        times=[WordTime(start, end) for start, end in times],
        keep_corrections=False,
    )
    source = Recording.Source.EAF if name.lower().endswith(".eaf") else Recording.Source.TEXTGRID
    Recording.objects.filter(pk=recording.pk).update(
        status=Recording.Status.FINISHED,
        source=source,
        error="",
        problems=[],
        beam=None,
        score=None,
        aligned_at=timezone.now(),
        progress_at=timezone.now(),
    )
    if log:
        material_change_record(
            study=study,
            user=user,
            what=f"Imported the timing of {monologue.slug} from {name[:100]}",
        )
    recording.refresh_from_db()
    return recording


def recording_status(*, recording: Recording) -> dict:
    """Return what the alignment's status endpoint and the monologues page show of it."""
    stage, done, total = recording.progress_stage, recording.progress_done, recording.progress_total
    return computation_status(
        recording,
        progress=f"{stage} ({done} of {total} beams tried)" if total else stage or "waiting",
        hint="Alignment is done by a worker beside the web server:",
        url=reverse("study-monologues", args=[recording.monologue.study.slug]),
    ) | {"error": recording.error, "problems": len(recording.problems)}
