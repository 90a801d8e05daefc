"""The monologues page and its services: transcripts, edits, order, protection, access."""

import pytest
from django.urls import reverse

from studies import monologues as services
from studies import protection
from studies.models import Monologue, StudyChange, Utterance
from studies.monologues import MAX_UTTERANCE_CHARS, TranscriptError, transcript_parse
from tests.factories import MonologueFactory, StudyFactory, UtteranceFactory

pytestmark = pytest.mark.django_db

TWO = "# Kitchen\nLook at the tube.\nIt is red.\n\nTake the box.\nPut it down.\nThat one.\n"


def test_transcript_parse_splits_monologues_at_blank_lines_and_reads_titles():
    parsed = transcript_parse("\n\n" + TWO.replace("\n\n", "\n\n\n") + "\n\n")
    assert [(m.title, m.utterances) for m in parsed] == [
        ("Kitchen", ("Look at the tube.", "It is red.")),
        ("", ("Take the box.", "Put it down.", "That one.")),
    ]
    assert [m.first_line for m in parsed] == [4, 8]


def test_transcript_parse_collapses_spaces_and_accepts_windows_line_ends():
    parsed = transcript_parse("  Look   at\tthe tube.  \r\nIt is red.\r\n")
    assert parsed[0].utterances == ("Look at the tube.", "It is red.")


def test_transcript_parse_names_every_bad_line():
    text = "Fine.\n" + "x" * (MAX_UTTERANCE_CHARS + 1) + "\n\n# Lonely\n\nBell\x07 here.\n"
    with pytest.raises(TranscriptError) as caught:
        transcript_parse(text)
    assert caught.value.problems == [
        f"line 2: longer than {MAX_UTTERANCE_CHARS} characters ({MAX_UTTERANCE_CHARS + 1}); "
        "put one utterance on each line",
        "line 6: holds a control character",
        "line 4: the title 'Lonely' has no utterances below it",
    ]


def test_transcript_parse_refuses_an_empty_transcript():
    with pytest.raises(TranscriptError) as caught:
        transcript_parse("\n  \n")
    assert caught.value.problems == [
        "The transcript holds no utterance: write one utterance on each line."
    ]


def test_transcript_creates_monologues_after_the_existing_ones(researcher):
    study = StudyFactory()
    MonologueFactory(study=study, slug="m1", order=1)
    created = services.monologues_from_transcript(study=study, text=TWO, user=researcher)
    assert [(m.slug, m.title, m.order) for m in created] == [
        ("m2", "Kitchen", 2),
        ("m3", "Monologue 3", 3),
    ]
    assert list(created[1].utterances.values_list("order", "text")) == [
        (1, "Take the box."),
        (2, "Put it down."),
        (3, "That one."),
    ]
    assert StudyChange.objects.filter(study=study, user=researcher).exists()


def _page(study):
    return reverse("study-monologues", args=[study.slug])


def test_page_previews_a_transcript_without_writing(client, researcher):
    study = StudyFactory()
    client.force_login(researcher)
    response = client.post(_page(study), {"action": "transcript-preview", "transcript": TWO})
    assert response.status_code == 200
    html = response.content.decode()
    assert "Preview: 2 monologues" in html and "Put it down." in html
    assert "Add 2 monologues" in html
    assert not Monologue.objects.filter(study=study).exists()


def test_page_shows_transcript_problems_and_writes_nothing(client, researcher):
    study = StudyFactory()
    client.force_login(researcher)
    text = "Fine.\n" * 6 + "y" * (MAX_UTTERANCE_CHARS + 5)
    for action in ("transcript-preview", "transcript"):
        response = client.post(_page(study), {"action": action, "transcript": text}, follow=True)
        assert f"line 7: longer than {MAX_UTTERANCE_CHARS} characters" in response.content.decode()
    assert not Monologue.objects.filter(study=study).exists()


def test_page_adds_the_transcript_and_lists_it(client, researcher):
    study = StudyFactory()
    client.force_login(researcher)
    response = client.post(_page(study), {"action": "transcript", "transcript": TWO}, follow=True)
    html = response.content.decode()
    assert "Added 2 monologue(s) with 5 utterance(s)." in html
    assert 'data-utterance="m2-3"' in html and 'value="That one."' in html


def test_edit_title_and_text_one_at_a_time(client, researcher):
    utterance = UtteranceFactory(order=1, text="Old words.")
    monologue = utterance.monologue
    client.force_login(researcher)
    page = _page(monologue.study)
    client.post(page, {"action": "monologue-edit", "monologue": monologue.pk, "title": " New  "})
    client.post(page, {"action": "utterance-edit", "utterance": utterance.pk, "text": "New words."})
    monologue.refresh_from_db()
    utterance.refresh_from_db()
    assert (monologue.title, utterance.text) == ("New", "New words.")


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"action": "monologue-edit", "title": "  "}, "A monologue needs a title."),
        ({"action": "utterance-edit", "text": ""}, "The utterance is empty"),
        ({"action": "utterance-edit", "text": "a\nb"}, "has more than one line"),
        (
            {"action": "utterance-edit", "text": "z" * (MAX_UTTERANCE_CHARS + 1)},
            f"longer than {MAX_UTTERANCE_CHARS} characters",
        ),
        ({"action": "utterance-add", "text": " "}, "The utterance is empty"),
    ],
)
def test_bad_edits_are_refused_with_a_message_and_nothing_changes(
    client, researcher, fields, message
):
    utterance = UtteranceFactory(order=1, text="Old words.")
    monologue = utterance.monologue
    client.force_login(researcher)
    ids = {"monologue": monologue.pk, "utterance": utterance.pk}
    response = client.post(_page(monologue.study), {**ids, **fields}, follow=True)
    assert message in response.content.decode()
    monologue.refresh_from_db()
    utterance.refresh_from_db()
    assert (monologue.title, utterance.text) == (monologue.title, "Old words.")
    assert monologue.utterances.count() == 1
    json = client.post(_page(monologue.study), {**ids, **fields}, HTTP_ACCEPT="application/json")
    assert json.status_code == 400 and message in json.json()["error"]


def test_rows_of_another_study_are_not_found(client, researcher):
    utterance = UtteranceFactory(order=1)
    client.force_login(researcher)
    other = StudyFactory()
    response = client.post(
        _page(other), {"action": "utterance-edit", "utterance": utterance.pk, "text": "Hijack."}
    )
    assert response.status_code == 404
    utterance.refresh_from_db()
    assert utterance.text != "Hijack."


def _study_with(*lengths):
    study = StudyFactory()
    monologues = []
    for index, length in enumerate(lengths, start=1):
        monologue = MonologueFactory(study=study, slug=f"m{index}", order=index)
        for order in range(1, length + 1):
            UtteranceFactory(monologue=monologue, order=order, text=f"m{index} u{order}")
        monologues.append(monologue)
    return study, monologues


def _texts(monologue):
    return list(monologue.utterances.order_by("order").values_list("text", flat=True))


def test_utterance_move_renumbers_inside_the_unique_order(researcher):
    _, (monologue,) = _study_with(4)
    last = monologue.utterances.get(order=4)
    services.utterance_move(utterance=last, position=1, user=researcher)
    assert _texts(monologue) == ["m1 u4", "m1 u1", "m1 u2", "m1 u3"]
    services.utterance_move(utterance=last, position=99, user=researcher)
    assert _texts(monologue) == ["m1 u1", "m1 u2", "m1 u3", "m1 u4"]
    assert list(monologue.utterances.values_list("order", flat=True)) == [1, 2, 3, 4]


def test_monologue_move_and_delete_keep_orders_contiguous(client, researcher):
    study, (m1, m2, m3) = _study_with(1, 2, 1)
    client.force_login(researcher)
    answer = client.post(
        _page(study),
        {"action": "monologue-move", "monologue": m3.pk, "position": 1},
        HTTP_ACCEPT="application/json",
    ).json()
    assert answer["order"] == [m3.pk, m1.pk, m2.pk]
    services.monologue_delete(monologue=m1, user=researcher)
    assert list(study.monologues.values_list("slug", "order")) == [("m3", 1), ("m2", 2)]


def test_utterance_delete_closes_the_gap(researcher):
    _, (monologue,) = _study_with(3)
    services.utterance_delete(utterance=monologue.utterances.get(order=2), user=researcher)
    assert list(monologue.utterances.values_list("order", "text")) == [(1, "m1 u1"), (2, "m1 u3")]


def test_bad_positions_are_a_bad_request(client, researcher):
    study, (monologue,) = _study_with(2)
    client.force_login(researcher)
    response = client.post(
        _page(study), {"action": "monologue-move", "monologue": monologue.pk, "position": "x"}
    )
    assert response.status_code == 400


@pytest.fixture
def refusing_guard(monkeypatch):
    """Register a guard that refuses every change, as annotator's and survey's do with data."""
    asked = []

    def guard(*, study, change, target):
        asked.append((change, target))
        return [f"Refused {change}: this study has data. Duplicate the study to change it."]

    monkeypatch.setattr(protection, "_guards", [guard])
    return asked


@pytest.mark.parametrize(
    ("action", "change"),
    [
        ("utterance-edit", "utterance_text"),
        ("utterance-delete", "utterance_delete"),
        ("utterance-add", "monologue_length"),
        ("utterance-move", "utterance_order"),
        ("monologue-delete", "monologue_delete"),
    ],
)
def test_protected_changes_are_refused_with_the_guards_message(
    client, researcher, refusing_guard, action, change
):
    study, (monologue,) = _study_with(3)
    utterance = monologue.utterances.get(order=2)
    client.force_login(researcher)
    fields = {
        "action": action,
        "monologue": monologue.pk,
        "utterance": utterance.pk,
        "text": "Changed.",
        "position": 1,
    }
    response = client.post(_page(study), fields, HTTP_ACCEPT="application/json")
    assert response.status_code == 409
    assert response.json()["problems"] == [
        f"Refused {change}: this study has data. Duplicate the study to change it."
    ]
    assert refusing_guard[0][0] == change
    assert _texts(monologue) == ["m1 u1", "m1 u2", "m1 u3"]
    assert Monologue.objects.filter(pk=monologue.pk).exists()
    shown = client.post(_page(study), fields, follow=True).content.decode()
    assert f"Refused {change}" in shown


def test_harmless_edits_pass_the_guards_and_are_recorded(client, researcher, refusing_guard):
    study, (m1, m2) = _study_with(1, 1)
    client.force_login(researcher)
    client.post(_page(study), {"action": "monologue-edit", "monologue": m1.pk, "title": "Renamed"})
    client.post(_page(study), {"action": "monologue-move", "monologue": m2.pk, "position": 1})
    assert list(study.monologues.values_list("title", flat=True))[1] == "Renamed"
    assert refusing_guard == []
    assert StudyChange.objects.filter(study=study).count() == 2


def test_unchanged_text_and_no_op_moves_ask_no_guard(researcher, refusing_guard):
    _, (monologue,) = _study_with(2)
    first = monologue.utterances.get(order=1)
    services.utterance_update(utterance=first, text=first.text, user=researcher)
    services.utterance_move(utterance=first, position=1, user=researcher)
    assert refusing_guard == []


def test_page_lists_monologues_for_a_researcher(client, researcher):
    study, _ = _study_with(2, 3)
    client.force_login(researcher)
    html = client.get(_page(study)).content.decode()
    assert html.count('class="utterance"') == 5
    assert 'data-utterance="m2-3"' in html and "no audio" in html


@pytest.mark.parametrize("name", ["study-monologues", "study-distractors"])
def test_only_researchers_may_open_or_post(client, annotator, name):
    study, (monologue,) = _study_with(1)
    url = reverse(name, args=[study.slug])
    fields = {"action": "monologue-delete", "monologue": monologue.pk}
    anonymous = client.post(url, fields)
    assert anonymous.status_code == 302 and "/accounts/login/" in anonymous["Location"]
    client.force_login(annotator)
    assert client.get(url).status_code == 403
    assert client.post(url, fields).status_code == 403
    assert Monologue.objects.filter(pk=monologue.pk).exists()
    assert Utterance.objects.filter(monologue=monologue).count() == 1


def test_only_the_monologues_page_may_play_a_recording_from_a_blob(client, researcher):
    study = StudyFactory()
    client.force_login(researcher)
    policy = client.get(_page(study))["Content-Security-Policy"]
    assert "media-src 'self' blob:" in policy and "script-src 'self';" in policy
    other = client.get(reverse("study-distractors", args=[study.slug]))
    assert "blob:" not in other["Content-Security-Policy"]


# --- With the real guards (annotator's mentions, survey's participants) ---------------------


def _post_json(client, study, **fields):
    return client.post(_page(study), fields, HTTP_ACCEPT="application/json")


def test_the_text_of_an_utterance_with_mentions_cannot_change(client, researcher):
    from tests.annotator.factories import MentionFactory

    study, (monologue,) = _study_with(2)
    utterance = monologue.utterances.get(order=1)
    MentionFactory(utterance=utterance)
    client.force_login(researcher)
    answer = _post_json(
        client, study, action="utterance-edit", utterance=utterance.pk, text="Other words."
    )
    assert answer.status_code == 409
    (problem,) = answer.json()["problems"]
    assert problem.startswith(f"The text of utterance 1 of {monologue.title} cannot change")
    assert protection.DUPLICATE_HINT in problem
    utterance.refresh_from_db()
    assert utterance.text == "m1 u1"
    # Its neighbour without mentions may still be edited.
    other = monologue.utterances.get(order=2)
    assert _post_json(
        client, study, action="utterance-edit", utterance=other.pk, text="Fixed."
    ).json()["ok"]


def test_a_monologue_participants_were_assigned_keeps_its_length_and_order(client, researcher):
    from survey.models import Participant, State
    from survey.services.cells import cells_sync

    study, (monologue,) = _study_with(3)
    cell = next(c for c in cells_sync(study=study) if c.monologue_id == monologue.pk)
    Participant.objects.create(
        study=study, token="p1", platform="direct", cell=cell, state=State.LISTEN
    )
    client.force_login(researcher)
    first = monologue.utterances.get(order=1)
    refusals = [
        _post_json(client, study, action="utterance-add", monologue=monologue.pk, text="More."),
        _post_json(client, study, action="utterance-delete", utterance=first.pk),
        _post_json(client, study, action="utterance-move", utterance=first.pk, position=3),
        _post_json(client, study, action="monologue-delete", monologue=monologue.pk),
    ]
    for answer in refusals:
        assert answer.status_code == 409
        assert "1 participant was assigned a prefix of it" in answer.json()["error"]
    assert _texts(monologue) == ["m1 u1", "m1 u2", "m1 u3"]
    # Renaming is harmless.
    assert _post_json(
        client, study, action="monologue-edit", monologue=monologue.pk, title="Renamed"
    ).json()["ok"]
