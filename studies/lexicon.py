"""Write a study's lexicon: how the aligner pronounces words its dictionary lacks."""

from django.db import transaction

from studies.alignment import monologue_tokens, recording_align_queue
from studies.models import LexiconEntry, Recording, Study
from studies.pronunciations import PronunciationError, pronunciation_clean
from studies.protection import material_change_record
from studies.transcript import WORD, dictionary_spelling

MAX_WORD_CHARS = LexiconEntry._meta.get_field("word").max_length
MAX_PRONUNCIATION_CHARS = LexiconEntry._meta.get_field("pronunciation").max_length


class LexiconRefused(ValueError):
    """A lexicon entry that cannot be stored; the message says why."""


def lexicon_word_checked(word: str) -> str:
    """Return word as the lexicon stores it, or raise LexiconRefused saying why it cannot be."""
    spelling = dictionary_spelling(word.strip())
    if not spelling:
        raise LexiconRefused("Write the word as the transcript spells it.")
    if len(spelling) > MAX_WORD_CHARS:
        raise LexiconRefused(f"A word has at most {MAX_WORD_CHARS} characters.")
    if WORD.fullmatch(spelling) is None:
        raise LexiconRefused(
            f"“{spelling}” is not one word of a transcript (letters, digits, ' and -, no spaces)."
        )
    return spelling


def _realign(study: Study, spelling: str, user) -> int:
    """Queue again the alignments of the monologues that say spelling; return how many."""
    recordings = Recording.objects.filter(monologue__study=study).select_related("monologue")
    queued = 0
    for recording in recordings:
        if recording.is_pending:
            continue
        if any(t.spelling == spelling for _, _, t in monologue_tokens(recording.monologue)):
            recording_align_queue(recording=recording, user=user)
            queued += 1
    return queued


@transaction.atomic
def lexicon_entry_set(*, study: Study, word: str, pronunciation: str, user=None) -> LexiconEntry:
    """Store how word is pronounced in study (ARPAbet) and align again the recordings saying it.

    Raise LexiconRefused (the word) or PronunciationError (the phones); nothing is written then.
    """
    spelling = lexicon_word_checked(word)
    phones = pronunciation_clean(pronunciation)
    if len(phones) > MAX_PRONUNCIATION_CHARS:
        raise PronunciationError(
            f"A pronunciation has at most {MAX_PRONUNCIATION_CHARS} characters."
        )
    entry, created = LexiconEntry.objects.update_or_create(
        study=study, word=spelling, defaults={"pronunciation": phones}
    )
    material_change_record(
        study=study,
        user=user,
        what=f"{'Added' if created else 'Changed'} the pronunciation of {spelling}: {phones}",
    )
    _realign(study, spelling, user)
    return entry


@transaction.atomic
def lexicon_entry_delete(*, entry: LexiconEntry, user=None) -> None:
    """Remove a lexicon entry and align again the recordings that said its word."""
    study, spelling = entry.study, entry.word
    entry.delete()
    material_change_record(study=study, user=user, what=f"Removed the pronunciation of {spelling}")
    _realign(study, spelling, user)
