"""The database keeps recordings, words and lexicon entries consistent whatever writes them."""

import pytest
from django.core.files.base import ContentFile
from django.db import IntegrityError, transaction

from studies.models import LexiconEntry, Recording, Utterance, Word
from tests.factories import UtteranceFactory

pytestmark = pytest.mark.django_db


def _word(utterance, **fields):
    values = {"index": 1, "text": "take", "char_start": 0, "char_end": 4} | fields
    return Word.objects.create(utterance=utterance, **values)


def _refused(make):
    with pytest.raises(IntegrityError), transaction.atomic():
        make()


def test_a_word_keeps_its_place_and_times():
    utterance = UtteranceFactory(text="take the tube")
    word = _word(utterance, start_seconds=0.1, end_seconds=0.4, start_corrected=True)
    assert list(utterance.words.all()) == [word]
    _refused(lambda: _word(utterance))  # the same index twice
    _refused(lambda: _word(utterance, index=0))
    _refused(lambda: _word(utterance, index=2, text=""))
    _refused(lambda: _word(utterance, index=2, char_start=4, char_end=4))
    _refused(lambda: _word(utterance, index=2, start_seconds=0.5, end_seconds=0.4))
    _refused(lambda: _word(utterance, index=2, start_seconds=-0.1, end_seconds=0.4))
    _refused(lambda: _word(utterance, index=2, start_seconds=0.5))
    _refused(lambda: _word(utterance, index=2, start_corrected=True))
    _refused(lambda: _word(utterance, index=2, end_corrected=True))
    assert utterance.words.count() == 1


def test_an_utterance_has_both_times_or_none():
    utterance = UtteranceFactory()
    Utterance.objects.filter(pk=utterance.pk).update(start_seconds=1.0, end_seconds=2.5)
    _refused(lambda: Utterance.objects.filter(pk=utterance.pk).update(end_seconds=0.5))
    _refused(lambda: Utterance.objects.filter(pk=utterance.pk).update(end_seconds=None))


def test_a_recording_is_one_per_monologue_and_finishes_with_a_source():
    utterance = UtteranceFactory()
    monologue = utterance.monologue

    def make(**fields):
        values = {"kind": "audio", "duration_seconds": 3.0} | fields
        recording = Recording(monologue=monologue, **values)
        recording.file.save("m.wav", ContentFile(b"RIFF"), save=False)
        recording.save()
        return recording

    recording = make()
    assert monologue.recording == recording and recording.status == "queued"
    _refused(make)  # a second one
    Recording.objects.all().delete()
    _refused(lambda: make(kind="image"))
    _refused(lambda: make(duration_seconds=0))
    _refused(lambda: make(status="finished"))  # no source
    _refused(lambda: make(status="failed"))  # no error
    _refused(lambda: make(source="guessed"))
    assert make(status="finished", source="aligner").is_finished


def test_a_lexicon_has_each_word_once():
    study = UtteranceFactory().monologue.study
    LexiconEntry.objects.create(study=study, word="sprocket", pronunciation="S P R AA1 K AH0 T")
    _refused(lambda: LexiconEntry.objects.create(study=study, word="sprocket", pronunciation="S"))
    _refused(lambda: LexiconEntry.objects.create(study=study, word="", pronunciation="S"))
    _refused(lambda: LexiconEntry.objects.create(study=study, word="gizmo", pronunciation=""))
