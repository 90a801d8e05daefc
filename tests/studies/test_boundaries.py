"""Correcting a boundary by hand: kept between its neighbours, marked, utterance times follow."""

import re

import pytest
from django.urls import reverse

from studies.boundaries import BoundaryRefused, word_boundary_set
from studies.models import Study, StudyChange, Utterance, Word
from studies.protection import MaterialProtected
from tests.factories import StudyFactory
from tests.studies.timed_material import TWO_UTTERANCES, timed_monologue

pytestmark = pytest.mark.django_db


@pytest.fixture
def monologue():
    return timed_monologue(TWO_UTTERANCES)


def word(monologue, utterance, index):
    return Word.objects.get(utterance__monologue=monologue, utterance__order=utterance, index=index)


def times(monologue):
    return [
        (w.start_seconds, w.end_seconds)
        for w in Word.objects.filter(utterance__monologue=monologue).order_by(
            "utterance__order", "index"
        )
    ]


def test_a_shared_boundary_moves_both_words_and_marks_them_corrected(monologue):
    take = word(monologue, 1, 1)
    moved = word_boundary_set(word=take, edge="end", seconds=0.6504, user=None)
    assert (moved.end_seconds, moved.end_corrected, moved.start_corrected) == (0.65, True, False)
    the = word(monologue, 1, 2)
    assert (the.start_seconds, the.start_corrected, the.end_corrected) == (0.65, True, False)
    assert times(monologue)[:3] == [(0.3, 0.65), (0.65, 0.8), (0.8, 1.3)]
    assert StudyChange.objects.filter(what__contains="Moved the end of word 1 “Take”").exists()


def test_an_utterance_boundary_moves_the_utterance_times(monologue):
    now = word(monologue, 2, 1)
    word_boundary_set(word=now, edge="start", seconds=1.7)
    second = Utterance.objects.get(monologue=monologue, order=2)
    assert (second.start_seconds, second.end_seconds) == (1.7, 3.0)
    tube = word(monologue, 1, 3)
    word_boundary_set(word=tube, edge="end", seconds=1.45)
    first = Utterance.objects.get(monologue=monologue, order=1)
    assert (first.start_seconds, first.end_seconds) == (0.3, 1.45)
    # A pause's two sides are two boundaries: the next word's start did not move.
    assert word(monologue, 2, 1).start_seconds == 1.7


@pytest.mark.parametrize(
    ("utterance", "index", "edge", "seconds", "message"),
    [
        (
            1,
            1,
            "start",
            -0.1,
            "The start of “Take” cannot come before the recording's start (0.000 s).",
        ),
        (1, 1, "start", 0.61, "The start of “Take” cannot come after its end (0.600 s)."),
        (1, 1, "end", 0.85, "The end of “Take” cannot come after the end of “the” (0.800 s)."),
        (
            1,
            2,
            "start",
            0.2,
            "The start of “the” cannot come before the start of “Take” (0.300 s).",
        ),
        (2, 1, "start", 1.2, "The start of “Now” cannot come before the end of “tube” (1.300 s)."),
        (1, 3, "end", 2.0, "The end of “tube” cannot come after the start of “Now” (1.900 s)."),
        (2, 3, "end", 3.6, "The end of “it” cannot come after the end of the recording (3.500 s)."),
        (2, 2, "end", 2.8, "The end of “insert” cannot come after the start of “it” (2.750 s)."),
        (1, 1, "middle", 0.4, "A boundary is a word's start or its end."),
        (1, 1, "end", "soon", "A boundary is a number of seconds."),
        (1, 1, "end", "nan", "A boundary is a number of seconds."),
        (1, 1, "end", "inf", "A boundary is a number of seconds."),
        (1, 1, "end", None, "A boundary is a number of seconds."),
    ],
)
def test_a_boundary_out_of_order_or_bounds_is_refused_and_nothing_changes(
    monologue, utterance, index, edge, seconds, message
):
    before = times(monologue)
    with pytest.raises(BoundaryRefused) as refusal:
        word_boundary_set(word=word(monologue, utterance, index), edge=edge, seconds=seconds)
    assert str(refusal.value) == message
    assert times(monologue) == before
    assert not Word.objects.filter(start_corrected=True).exists()
    assert not Word.objects.filter(end_corrected=True).exists()


def test_an_untimed_word_or_a_monologue_without_recording_is_refused(monologue):
    lost = word(monologue, 2, 2)
    Word.objects.filter(pk=lost.pk).update(start_seconds=None, end_seconds=None)
    lost.refresh_from_db()
    with pytest.raises(
        BoundaryRefused, match=re.escape("“insert” has no time yet: align the recording first.")
    ):
        word_boundary_set(word=lost, edge="start", seconds=2.3)
    monologue.recording.delete()
    take = word(monologue, 1, 1)
    with pytest.raises(
        BoundaryRefused, match=re.escape("Monologue 1 has no recording: upload one first.")
    ):
        word_boundary_set(word=take, edge="start", seconds=0.2)


def test_a_boundary_participants_heard_cannot_move(monologue):
    from survey.models import Cell, Participant

    study = monologue.study
    Study.objects.filter(pk=study.pk).update(status=Study.CLOSED)
    cell = Cell.objects.create(study=study, monologue=monologue, prefix=1)
    Participant.objects.create(
        study=study, token="heard", platform=Participant.Platform.DIRECT, cell=cell
    )
    before = times(monologue)
    with pytest.raises(MaterialProtected):
        word_boundary_set(word=word(monologue, 1, 1), edge="end", seconds=0.65)
    assert times(monologue) == before


def _post(client, monologue, **fields):
    url = reverse("study-monologue-boundary", args=[monologue.study.slug, monologue.slug])
    return client.post(url, fields, HTTP_ACCEPT="application/json")


def test_the_endpoint_saves_and_answers_the_new_times(client, researcher, monologue):
    client.force_login(researcher)
    take = word(monologue, 1, 1)
    answer = _post(client, monologue, word=take.pk, edge="start", seconds="0.25")
    assert answer.status_code == 200
    data = answer.json()
    assert data["message"] == "Saved: the start of “Take” at 0.250 s."
    assert data["word"] == {
        "id": take.pk,
        "start": 0.25,
        "end": 0.6,
        "startCorrected": True,
        "endCorrected": False,
    }
    assert data["utterance"]["start"] == 0.25


def test_the_endpoint_refuses_bad_input_with_the_reason(client, researcher, monologue):
    client.force_login(researcher)
    take = word(monologue, 1, 1)
    answer = _post(client, monologue, word=take.pk, edge="end", seconds="9")
    assert answer.status_code == 400
    assert (
        answer.json()["error"] == "The end of “Take” cannot come after the end of “the” (0.800 s)."
    )
    other = timed_monologue(TWO_UTTERANCES, slug="m2", study=monologue.study)
    # A word of another monologue, or no word at all, is not found.
    assert (
        _post(client, monologue, word=word(other, 1, 1).pk, edge="end", seconds="0.7").status_code
        == 404
    )
    assert _post(client, monologue, word="x", edge="end", seconds="0.7").status_code == 404
    assert word(monologue, 1, 1).end_seconds == 0.6


def test_the_waveform_is_the_recordings_peaks(client, researcher, monologue):
    client.force_login(researcher)
    url = reverse("study-monologue-waveform", args=[monologue.study.slug, monologue.slug])
    data = client.get(url).json()
    assert data["duration"] == 3.5 and data["perSecond"] == 100
    assert len(data["peaks"]) == 350
    # Silence before the first word, the tone within it, silence in the pause between utterances.
    assert max(data["peaks"][:29]) == 0
    assert min(data["peaks"][31:59]) > 200
    assert max(data["peaks"][131:189]) == 0


def _page(client, monologue):
    return client.get(reverse("study-monologue", args=[monologue.study.slug, monologue.slug]))


def test_the_monologue_page_says_what_is_missing_without_timing(client, researcher):
    from tests.factories import MonologueFactory, UtteranceFactory

    bare = MonologueFactory(study=StudyFactory(status=Study.DRAFT), slug="m1")
    UtteranceFactory(monologue=bare, order=1, text="Take it.")
    client.force_login(researcher)
    page = _page(client, bare).content.decode()
    assert "This monologue has no recording yet" in page
    assert "data-play-utterance" not in page and "data-waveform" not in page
    timed = timed_monologue(TWO_UTTERANCES, slug="m2")
    Word.objects.filter(utterance__monologue=timed).update(start_seconds=None, end_seconds=None)
    page = _page(client, timed).content.decode()
    assert "The recording is not aligned to the transcript yet" in page
    assert "data-play-utterance" not in page


def test_an_analyst_hears_the_words_but_gets_no_handles(client, monologue):
    from studies.memberships import ANALYST, OWNER
    from studies.models import StudyMembership
    from tests.factories import ResearcherFactory

    owner, analyst = ResearcherFactory(username="olga"), ResearcherFactory(username="ann")
    StudyMembership.objects.create(study=monologue.study, user=owner, role=OWNER)
    StudyMembership.objects.create(study=monologue.study, user=analyst, role=ANALYST)
    client.force_login(analyst)
    page = _page(client, monologue).content.decode()
    assert "data-play-utterance" in page and "data-waveform" not in page
    take = word(monologue, 1, 1)
    assert _post(client, monologue, word=take.pk, edge="end", seconds="0.7").status_code == 403
    assert word(monologue, 1, 1).end_seconds == 0.6


def test_a_corrected_boundary_survives_aligning_again(tmp_path):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from studies import alignment
    from tests.factories import MonologueFactory, UtteranceFactory
    from tests.speech import spoken_monologue

    texts = ["Take the tube.", "Now insert it."]
    monologue = MonologueFactory(study=StudyFactory(status=Study.DRAFT))
    for order, text in enumerate(texts, start=1):
        UtteranceFactory(monologue=monologue, order=order, text=text)
    path, _ = spoken_monologue(texts, tmp_path / "take.wav")
    upload = SimpleUploadedFile("take.wav", path.read_bytes())
    recording = alignment.recording_set(monologue=monologue, upload=upload)
    now = word(monologue, 2, 1)
    moved_to = round(now.start_seconds - 0.04, 3)
    word_boundary_set(word=now, edge="start", seconds=moved_to)
    recording.refresh_from_db()
    first_aligned = recording.aligned_at
    # Queued again, it is aligned at once (the tests' task backend runs tasks immediately).
    recording = alignment.recording_align_queue(recording=recording)
    if recording.is_pending:
        recording = alignment.recording_align_execute(recording_id=recording.pk)
    assert recording.status == "finished" and recording.aligned_at > first_aligned
    now = word(monologue, 2, 1)
    assert (now.start_seconds, now.start_corrected) == (moved_to, True)
    assert Utterance.objects.get(monologue=monologue, order=2).start_seconds == moved_to
