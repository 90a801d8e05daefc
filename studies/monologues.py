"""Write a study's monologues and utterances: transcripts, edits, order and audio."""

from dataclasses import dataclass
from pathlib import PurePosixPath

from django.core.files.base import ContentFile
from django.db import transaction
from django.db.models import F, Max

from studies.alignment import recording_transcript_changed
from studies.audio import KIND_SUFFIXES, NOT_UNIVERSAL, AudioError, audio_duration, audio_kind
from studies.models import Monologue, Study, Utterance
from studies.protection import MaterialProtected, material_change_record, material_check
from studies.renditions import universal_rendition

# One line of a transcript is one utterance, spoken in one breath: longer lines are mistakes
# (a paragraph pasted whole) more often than utterances.
MAX_UTTERANCE_CHARS = 600
MAX_TITLE_CHARS = Monologue._meta.get_field("title").max_length
MAX_TRANSCRIPT_LINES = 5000
# Far above any position, so rows moved there never meet a row that keeps its place.
_ORDER_OFFSET = 1_000_000


class TranscriptError(ValueError):
    """A transcript that cannot be read; problems holds one line per fault, naming its line."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


@dataclass(frozen=True)
class ParsedMonologue:
    """One monologue of a pasted transcript: its title (may be empty) and utterance texts."""

    title: str
    utterances: tuple[str, ...]
    first_line: int


def transcript_parse(text: str) -> list[ParsedMonologue]:
    """Split a transcript into monologues (blank lines between) of utterances (one a line).

    A block's first line may be its title, written "# Title". Raise TranscriptError with every
    problem, each naming its line.
    """
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if len(lines) > MAX_TRANSCRIPT_LINES:
        raise TranscriptError([f"The transcript has more than {MAX_TRANSCRIPT_LINES} lines."])
    problems: list[str] = []
    blocks: list[list[tuple[int, str]]] = [[]]
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            if blocks[-1]:
                blocks.append([])
            continue
        if any(ord(c) < 32 and c != "\t" for c in line):
            problems.append(f"line {number}: holds a control character")
        elif len(line) > MAX_UTTERANCE_CHARS:
            problems.append(
                f"line {number}: longer than {MAX_UTTERANCE_CHARS} characters ({len(line)}); "
                "put one utterance on each line"
            )
        blocks[-1].append((number, " ".join(line.split())))
    monologues = []
    for block in (b for b in blocks if b):
        title = ""
        if block[0][1].startswith("#"):
            number, heading = block.pop(0)
            title = heading.lstrip("#").strip()
            if len(title) > MAX_TITLE_CHARS:
                problems.append(f"line {number}: a title longer than {MAX_TITLE_CHARS} characters")
            if not block:
                problems.append(f"line {number}: the title {title!r} has no utterances below it")
                continue
        monologues.append(
            ParsedMonologue(
                title=title, utterances=tuple(t for _, t in block), first_line=block[0][0]
            )
        )
    if not monologues and not problems:
        problems.append("The transcript holds no utterance: write one utterance on each line.")
    if problems:
        raise TranscriptError(problems)
    return monologues


def _free_slug(study: Study, taken: set[str]) -> str:
    number = len(taken) + 1
    while f"m{number}" in taken:
        number += 1
    return f"m{number}"


@transaction.atomic
def monologues_from_transcript(*, study: Study, text: str, user=None) -> list[Monologue]:
    """Append the transcript's monologues and their utterances to study, after its own."""
    parsed = transcript_parse(text)
    study = Study.objects.select_for_update().get(pk=study.pk)
    taken = set(study.monologues.values_list("slug", flat=True))
    order = study.monologues.aggregate(last=Max("order"))["last"] or 0
    created = []
    for entry in parsed:
        slug = _free_slug(study, taken)
        taken.add(slug)
        order += 1
        monologue = Monologue.objects.create(
            study=study, slug=slug, title=entry.title or f"Monologue {order}", order=order
        )
        Utterance.objects.bulk_create(
            Utterance(monologue=monologue, order=i, text=t)
            for i, t in enumerate(entry.utterances, start=1)
        )
        created.append(monologue)
    n = sum(len(e.utterances) for e in parsed)
    material_change_record(
        study=study,
        user=user,
        what=f"Added {len(created)} monologues ({n} utterances) from a transcript",
    )
    return created


def _title_checked(title: str) -> str:
    title = " ".join(title.split())
    if not title:
        raise ValueError("A monologue needs a title.")
    if len(title) > MAX_TITLE_CHARS:
        raise ValueError(f"A title may have at most {MAX_TITLE_CHARS} characters.")
    return title


def _text_checked(text: str) -> str:
    problems = [p.replace("line 1: ", "") for p in _line_problems(text)]
    if problems:
        raise ValueError(f"The utterance {problems[0]}.")
    return " ".join(text.split())


def _line_problems(text: str) -> list[str]:
    text = text.strip()
    if not text:
        return ["line 1: is empty: an utterance needs its words"]
    if "\n" in text or "\r" in text:
        return ["line 1: has more than one line: add each utterance on its own"]
    try:
        transcript_parse(text)
    except TranscriptError as error:
        return error.problems
    return []


@transaction.atomic
def monologue_create(*, study: Study, title: str, user=None) -> Monologue:
    """Add an empty monologue at the end of study."""
    title = _title_checked(title)
    study = Study.objects.select_for_update().get(pk=study.pk)
    taken = set(study.monologues.values_list("slug", flat=True))
    order = (study.monologues.aggregate(last=Max("order"))["last"] or 0) + 1
    monologue = Monologue.objects.create(
        study=study, slug=_free_slug(study, taken), title=title, order=order
    )
    material_change_record(study=study, user=user, what=f"Added monologue {monologue.slug}")
    return monologue


@transaction.atomic
def monologue_update(*, monologue: Monologue, title: str, user=None) -> Monologue:
    """Rename monologue (a harmless edit, recorded)."""
    title = _title_checked(title)
    if title != monologue.title:
        Monologue.objects.filter(pk=monologue.pk).update(title=title)
        monologue.title = title
        material_change_record(
            study=monologue.study,
            user=user,
            what=f"Renamed monologue {monologue.slug} to {title!r}",
        )
    return monologue


@transaction.atomic
def monologue_delete(*, monologue: Monologue, user=None) -> None:
    """Delete monologue and its utterances, unless collected data depend on it."""
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="monologue_delete", target=monologue)
    slug, order = monologue.slug, monologue.order
    _delete_audio_files(Utterance.objects.filter(monologue=monologue))
    monologue.delete()
    _close_gap(Monologue.objects.filter(study=study), order)
    material_change_record(study=study, user=user, what=f"Deleted monologue {slug}")


@transaction.atomic
def utterance_create(*, monologue: Monologue, text: str, user=None) -> Utterance:
    """Add an utterance at the end of monologue, unless that changes data's prefixes."""
    text = _text_checked(text)
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="monologue_length", target=monologue)
    order = (monologue.utterances.aggregate(last=Max("order"))["last"] or 0) + 1
    utterance = Utterance.objects.create(monologue=monologue, order=order, text=text)
    material_change_record(study=study, user=user, what=f"Added utterance {utterance}")
    recording_transcript_changed(monologue=monologue, user=user)
    return utterance


@transaction.atomic
def utterance_update(*, utterance: Utterance, text: str, user=None) -> Utterance:
    """Change an utterance's text, unless annotations were made on the old text."""
    text = _text_checked(text)
    if text == utterance.text:
        return utterance
    study = Study.objects.select_for_update().get(pk=utterance.monologue.study_id)
    material_check(study=study, change="utterance_text", target=utterance)
    Utterance.objects.filter(pk=utterance.pk).update(text=text)
    utterance.text = text
    material_change_record(study=study, user=user, what=f"Changed the text of {utterance}")
    recording_transcript_changed(monologue=utterance.monologue, user=user)
    return utterance


@transaction.atomic
def utterance_delete(*, utterance: Utterance, user=None) -> None:
    """Delete an utterance and close the gap, unless collected data depend on it."""
    monologue = utterance.monologue
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    material_check(study=study, change="utterance_delete", target=utterance)
    material_check(study=study, change="monologue_length", target=monologue)
    name, order = str(utterance), utterance.order
    _delete_audio_files([utterance])
    utterance.delete()
    _close_gap(Utterance.objects.filter(monologue=monologue), order)
    material_change_record(study=study, user=user, what=f"Deleted utterance {name}")
    recording_transcript_changed(monologue=monologue, user=user)


def _close_gap(rows, order: int) -> None:
    """Move every row after position order one place up, through the offset (unique orders)."""
    later = rows.filter(order__gt=order)
    later.update(order=F("order") + _ORDER_OFFSET)
    rows.filter(order__gt=_ORDER_OFFSET).update(order=F("order") - _ORDER_OFFSET - 1)


def _reorder(rows, moved_pk: int, position: int) -> list[int]:
    """Put row moved_pk at 1-based position among rows, renumbering all 1..n; return the pks."""
    pks = list(rows.order_by("order").values_list("pk", flat=True))
    pks.remove(moved_pk)
    position = max(1, min(position, len(pks) + 1))
    pks.insert(position - 1, moved_pk)
    # Every row leaves for the offset first, so no two rows ever share a position.
    rows.update(order=F("order") + _ORDER_OFFSET)
    model = rows.model
    for new, pk in enumerate(pks, start=1):
        model.objects.filter(pk=pk).update(order=new)
    return pks


@transaction.atomic
def monologue_move(*, monologue: Monologue, position: int, user=None) -> list[int]:
    """Move monologue to 1-based position in its study; return the monologue ids in order."""
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    before = list(study.monologues.order_by("order").values_list("pk", flat=True))
    pks = _reorder(Monologue.objects.filter(study=study), monologue.pk, position)
    if pks != before:
        material_change_record(
            study=study,
            user=user,
            what=f"Moved monologue {monologue.slug} to {pks.index(monologue.pk) + 1}",
        )
    return pks


@transaction.atomic
def utterance_move(*, utterance: Utterance, position: int, user=None) -> list[int]:
    """Move utterance to 1-based position in its monologue; return the utterance ids in order."""
    monologue = utterance.monologue
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    rows = Utterance.objects.filter(monologue=monologue)
    before = list(rows.order_by("order").values_list("pk", flat=True))
    target = before.copy()
    target.remove(utterance.pk)
    target.insert(max(0, min(position - 1, len(target))), utterance.pk)
    if target == before:
        return before
    material_check(study=study, change="utterance_order", target=monologue)
    pks = _reorder(rows, utterance.pk, position)
    material_change_record(
        study=study,
        user=user,
        what=f"Moved utterance {utterance.text[:40]!r} of {monologue.slug} to {pks.index(utterance.pk) + 1}",
    )
    recording_transcript_changed(monologue=monologue, user=user)
    return pks


class AudioRefused(ValueError):
    """An upload that is not an accepted recording; the message says why."""


@transaction.atomic
def utterance_audio_set(*, utterance: Utterance, data: bytes, name: str, user=None) -> float:
    """Store data as the utterance's audio (and a Safari rendition if needed); return seconds."""
    study = Study.objects.select_for_update().get(pk=utterance.monologue.study_id)
    material_check(study=study, change="utterance_audio", target=utterance)
    kind = audio_kind(data)
    if kind is None:
        raise AudioRefused(
            f"{name}: the file's content is no audio format this app accepts "
            f"(OGG, MP3, WAV, M4A, WebM)"
        )
    suffix = KIND_SUFFIXES[kind]
    stored = f"{utterance.monologue.slug}-{utterance.order}{suffix}"
    try:
        seconds = audio_duration(data, PurePosixPath(name).stem + suffix)
    except AudioError as error:
        raise AudioRefused(str(error)) from None
    old = [f for f in (utterance.audio, utterance.audio_universal) if f]
    old_names = [f.name for f in old]
    utterance.audio.save(stored, ContentFile(data), save=False)
    utterance.audio_universal = ""
    if kind in NOT_UNIVERSAL:
        rendition = universal_rendition(data, suffix)
        if rendition is not None:
            utterance.audio_universal.save(
                f"{utterance.monologue.slug}-{utterance.order}-universal.m4a",
                ContentFile(rendition),
                save=False,
            )
    utterance.save(update_fields=["audio", "audio_universal"])
    storage = utterance.audio.storage
    new_names = {utterance.audio.name, utterance.audio_universal.name}
    for old_name in old_names:
        if old_name not in new_names:
            transaction.on_commit(lambda n=old_name: storage.delete(n))
    material_change_record(
        study=study, user=user, what=f"Set the audio of {utterance} ({kind}, {seconds:.2f} s)"
    )
    return seconds


@transaction.atomic
def utterance_audio_remove(*, utterance: Utterance, user=None) -> None:
    """Remove the utterance's audio and its rendition, unless participants need or heard it."""
    study = Study.objects.select_for_update().get(pk=utterance.monologue.study_id)
    if study.status == Study.LIVE and utterance.audio:
        # A live study stays ready: its next participant would be played nothing.
        raise MaterialProtected(
            [
                f"The audio of utterance {utterance.order} of {utterance.monologue.title} cannot "
                "be removed while the study is live: its participants would hear nothing. "
                "Upload another recording instead, or close the study first."
            ]
        )
    material_check(study=study, change="utterance_audio", target=utterance)
    _delete_audio_files([utterance])
    Utterance.objects.filter(pk=utterance.pk).update(audio="", audio_universal="")
    utterance.audio = utterance.audio_universal = ""
    material_change_record(study=study, user=user, what=f"Removed the audio of {utterance}")


def _delete_audio_files(utterances) -> None:
    """Delete the stored files of utterances once the transaction has committed."""
    for utterance in utterances:
        for field_file in (utterance.audio, utterance.audio_universal):
            if field_file:
                storage, name = field_file.storage, field_file.name
                transaction.on_commit(lambda s=storage, n=name: s.delete(n))
