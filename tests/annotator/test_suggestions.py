"""Suggestions: the suggester, its endpoints per role, accept and reject, and priming figures."""

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext
from django.urls import reverse
from rest_framework.test import APIClient

from annotator import selectors, services, suggester
from annotator.models import AnnotationSettings, Mention, SuggestionRejection
from core.models import CacheEntry
from tests.factories import AnnotatorFactory, ResearcherFactory, UtteranceFactory

pytestmark = pytest.mark.django_db

REJECT = "/api/annotator/suggestions/rejections/"


def client_for(user=None):
    client = APIClient()
    if user:
        client.force_login(user)
    return client


def suggestions_url(monologue):
    return reverse("annotator:api-suggestions", args=[monologue.id])


def link(annotator, utterance, text, *objects, suggested=False):
    start = utterance.text.index(text)
    return services.mention_create(
        annotator=annotator,
        utterance=utterance,
        start=start,
        end=start + len(text),
        text=text,
        object_ids=[o.id for o in objects],
        suggested=suggested,
    ).mention


def texts(annotator, monologue):
    found = selectors.suggestions_for_monologue(annotator=annotator, monologue=monologue)
    return {utt: [(s["text"], s["objects"]) for s in items] for utt, items in found.items()}


# The pure suggester.

OBJECTS = [
    suggester.Named(1, "Tube 1", ("the pipe",)),
    suggester.Named(2, "Tube 2"),
    suggester.Named(3, "Holder 1"),
    suggester.Named(4, "Holder 2"),
    suggester.Named(5, "Yellow-green connection", ("yellow-green mark",)),
]


def run(text, links=(), hidden=()):
    lexicon = suggester.lexicon_build(objects=OBJECTS, links=links)
    return [
        (s.text, s.objects, s.source)
        for s in suggester.suggest(text=text, lexicon=lexicon, objects=OBJECTS, hidden=hidden)
    ]


def test_full_noun_phrases_get_their_likeliest_object():
    assert run("Put the second holder next to the pipe at the yellow-green mark.") == [
        ("the second holder", (4,), "label"),
        ("the pipe", (1,), "alias"),
        ("the yellow-green mark", (5,), "alias"),
    ]


def test_the_annotators_own_links_come_before_the_labels():
    links = [("the tube", [2]), ("the tube", [2]), ("the tube", [1]), ("the two tubes", [1, 2])]
    assert run("Take the tube and the two tubes.", links) == [
        ("the tube", (2,), "yours"),
        ("the two tubes", (1, 2), "yours"),
    ]


@pytest.mark.parametrize("word", sorted(suggester.PRONOUNS_AND_DEMONSTRATIVES))
def test_pronouns_and_demonstratives_are_never_suggested_nor_learned(word):
    # Even after the annotator linked the word itself, and with a head that is known.
    links = [(word, [1]), (f"{word} tube", [1]), ("the tube", [1])]
    found = run(f"Now {word} and {word} tube go in {word} holder.", links)
    for text, _, _ in found:
        words = text.lower().split()
        assert word not in (words[0], words[-1]), found


def test_hidden_spans_are_not_suggested():
    text = "Take the tube and the holder."
    start = text.index("the tube")
    assert [t for t, _, _ in run(text, hidden=[(start, start + 3)])] == ["the holder"]


# The selector: one annotator's own work only, rejections, the setting, read-only.


@pytest.fixture
def tubes(small_study):
    """Return small_study with labels Tube and Box and a third utterance naming both again."""
    for key in ("tube", "box"):
        small_study[key].label = key.capitalize()
        small_study[key].save()
    small_study["u3"] = UtteranceFactory(
        monologue=small_study["monologue"], order=3, text="Hold the tube near the box."
    )
    return small_study


def test_another_annotators_links_are_never_used(tubes, annotator, other_annotator):
    link(other_annotator, tubes["u1"], "the tube", tubes["box"])
    found = texts(annotator, tubes["monologue"])
    # The labels alone: "the tube" is the Tube, not the Box the other annotator chose.
    assert found[tubes["u3"].id] == [
        ("the tube", [tubes["tube"].id]),
        ("the box", [tubes["box"].id]),
    ]
    link(annotator, tubes["u1"], "the tube", tubes["box"])
    assert texts(annotator, tubes["monologue"])[tubes["u3"].id][0] == (
        "the tube",
        [tubes["box"].id],
    )
    assert texts(other_annotator, tubes["monologue"])[tubes["u1"].id] == [
        ("the box", [tubes["box"].id])
    ]


def test_a_span_under_a_mention_is_not_suggested(tubes, annotator):
    link(annotator, tubes["u1"], "tube", tubes["tube"])
    assert texts(annotator, tubes["monologue"])[tubes["u1"].id] == [("the box", [tubes["box"].id])]


def test_rejected_suggestions_stay_hidden(tubes, annotator, other_annotator):
    u1 = tubes["u1"]
    start = u1.text.index("the box")
    client = client_for(annotator)
    body = {"utterance": u1.id, "start": start, "end": start + 7, "text": "the box"}
    assert client.post(REJECT, body, format="json").status_code == 204
    assert client.post(REJECT, body, format="json").status_code == 204  # kept once
    assert SuggestionRejection.objects.count() == 1
    response = client.get(suggestions_url(tubes["monologue"]), {"utterance": u1.id})
    assert [s["text"] for s in response.json()["suggestions"]] == ["the tube"]
    # Another annotator's rejection is theirs alone.
    assert ("the box", [tubes["box"].id]) in texts(other_annotator, tubes["monologue"])[u1.id]


def test_the_setting_off_gives_none_and_refuses_suggested_writes(tubes, annotator):
    services.annotation_settings_update(
        study=tubes["study"], max_topics=2, assignment_mode="everyone", suggestions=False
    )
    response = client_for(annotator).get(suggestions_url(tubes["monologue"]))
    assert response.json() == {"enabled": False, "suggestions": []}
    u1 = tubes["u1"]
    body = {"utterance": u1.id, "start": 5, "end": 13, "text": "the tube"}
    response = client_for(annotator).post(REJECT, body, format="json")
    assert response.status_code == 400
    assert response.json()["detail"] == "Suggestions are turned off for this study."
    response = client_for(annotator).post(
        "/api/annotator/mentions/",
        {**body, "objects": [tubes["tube"].id], "suggested": True},
        format="json",
    )
    assert response.status_code == 400
    assert response.json()["detail"] == "Suggestions are turned off for this study."
    assert not Mention.objects.exists() and not SuggestionRejection.objects.exists()


def test_a_submitted_monologue_gets_no_suggestions(tubes, annotator):
    services.submission_submit(annotator=annotator, monologue=tubes["monologue"])
    assert all(not items for items in texts(annotator, tubes["monologue"]).values())


def test_accepting_records_that_the_mention_was_suggested(tubes, annotator):
    u1 = tubes["u1"]
    response = client_for(annotator).post(
        "/api/annotator/mentions/",
        {"utterance": u1.id, "start": 5, "end": 13, "text": "the tube", "objects": [tubes["tube"].id],
         "suggested": True},
        format="json",
    )  # fmt: skip
    assert response.status_code == 201
    assert response.json()["mention"]["suggested"] is True
    mention = Mention.objects.get()
    assert mention.suggested
    # Undo and redo bring the flag back with the mention.
    services.action_undo(annotator=annotator, monologue=tubes["monologue"])
    services.action_redo(annotator=annotator, monologue=tubes["monologue"])
    assert Mention.objects.get().suggested


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"text": "the tub"}, "The text at 5..13 is 'the tube', not 'the tub'; reload the page."),
        ({"start": 13, "end": 5}, "The span 13..5 is not inside the text (0..36)."),
        ({"end": 99}, "The span 5..99 is not inside the text (0..36)."),
    ],
)
def test_a_bad_rejection_is_refused_and_stores_nothing(tubes, annotator, change, message):
    body = {"utterance": tubes["u1"].id, "start": 5, "end": 13, "text": "the tube", **change}
    response = client_for(annotator).post(REJECT, body, format="json")
    assert response.status_code == 400
    assert response.json()["detail"] == message
    assert not SuggestionRejection.objects.exists()


def test_each_role_reaches_only_what_it_may(tubes, annotator):
    url = suggestions_url(tubes["monologue"])
    body = {"utterance": tubes["u1"].id, "start": 5, "end": 13, "text": "the tube"}
    assert client_for().get(url).status_code == 403
    assert client_for().post(REJECT, body, format="json").status_code == 403
    researcher = ResearcherFactory()
    assert client_for(researcher).get(url).status_code == 403
    assert client_for(researcher).post(REJECT, body, format="json").status_code == 403
    assert client_for(annotator).get(url).status_code == 200
    # With explicit assignments an unassigned monologue does not exist for the annotator.
    AnnotationSettings.objects.create(study=tubes["study"], assignment_mode="explicit")
    assert client_for(annotator).get(url).status_code == 404
    assert client_for(annotator).post(REJECT, body, format="json").status_code == 404
    assert not SuggestionRejection.objects.exists()


def test_suggestions_take_a_fixed_number_of_queries(tubes, annotator):
    for _ in range(5):
        link(annotator, tubes["u1"], "the tube", tubes["tube"]).delete()
    link(annotator, tubes["u1"], "the tube", tubes["tube"])
    client = client_for(annotator)
    client.get(suggestions_url(tubes["monologue"]))
    with CaptureQueriesContext(connection) as queries:
        assert client.get(suggestions_url(tubes["monologue"])).status_code == 200
    # The throttle reads and writes its history in the cache, which lives one second: on a slow
    # run it expires between the two calls and is deleted on read, which is not the view's work.
    cache_table = CacheEntry._meta.db_table
    sql = [q["sql"] for q in queries if cache_table not in q["sql"]]
    assert len(sql) <= 8, sql


# The agreement page: kappa and accept rate apart for suggested and hand-made mentions.


def test_agreement_page_shows_priming_figures(tubes, annotator, other_annotator, client):
    u1, u3 = tubes["u1"], tubes["u3"]
    tube, box = tubes["tube"], tubes["box"]
    link(annotator, u1, "the tube", tube, suggested=True)
    link(annotator, u3, "the box", box, suggested=True)
    link(annotator, u1, "the box", box)
    services.suggestion_reject(annotator=annotator, utterance=u3, start=5, end=13, text="the tube")
    link(other_annotator, u1, "the tube", tube)
    link(other_annotator, u1, "the box", tube)
    for user in (annotator, other_annotator):
        services.submission_submit(annotator=user, monologue=tubes["monologue"])
    priming = selectors.suggestion_priming(study=tubes["study"])
    assert priming["suggested"]["n_mentions"] == 2
    assert priming["suggested"]["n_items"] == 2  # (u1, tube), (u3, box)
    assert priming["unsuggested"]["n_mentions"] == 3
    # (u1, box) only: (u1, tube) has a suggested mention, so it counts as suggested.
    assert priming["unsuggested"]["n_items"] == 1
    assert priming["rejected"] == 1
    assert priming["accept_rate"] == pytest.approx(2 / 3)
    rows = {row["annotator"]: row for row in priming["annotators"]}
    assert rows[annotator.username]["accept_rate"] == pytest.approx(2 / 3)
    assert rows[other_annotator.username]["accept_rate"] is None
    client.force_login(ResearcherFactory())
    page = client.get(reverse("annotator:agreement", args=[tubes["study"].slug])).content.decode()
    assert "Suggested and hand-made mentions" in page
    assert '<td class="num" id="accept-rate">67 %</td>' in page
    document = client.get(reverse("annotator:export-agreement", args=[tubes["study"].slug])).json()
    assert document["suggestions"]["accept_rate"] == pytest.approx(2 / 3)


def test_settings_page_turns_suggestions_off(tubes, client):
    client.force_login(ResearcherFactory())
    url = reverse("annotator:manage", args=[tubes["study"].slug])
    assert 'id="id_suggestions" checked' in client.get(url).content.decode()
    client.post(url, {"max_topics": 2, "assignment_mode": "everyone"})
    assert not selectors.annotation_settings_for(study=tubes["study"]).suggestions
    client.post(url, {"max_topics": 2, "assignment_mode": "everyone", "suggestions": "on"})
    assert selectors.annotation_settings_for(study=tubes["study"]).suggestions


def test_another_annotator_cannot_be_primed_through_the_api(tubes, annotator):
    link(annotator, tubes["u1"], "the tube", tubes["box"])
    stranger = AnnotatorFactory()
    response = client_for(stranger).get(suggestions_url(tubes["monologue"]))
    found = [(s["text"], s["objects"]) for s in response.json()["suggestions"]]
    assert ("the tube", [tubes["tube"].id]) in found
    assert ("the tube", [tubes["box"].id]) not in found
