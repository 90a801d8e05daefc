"""Notes and the unsure flag per mention, the next monologue after submitting, the set-up page."""

import csv
import io

import pytest
from django.core.exceptions import ValidationError
from django.db import DataError, IntegrityError, transaction
from django.test import Client
from rest_framework.test import APIClient

from annotator import exports, selectors, services
from annotator.models import AnnotationSettings, Mention, MentionAction
from tests.annotator.factories import AssignmentFactory
from tests.factories import AnnotatorFactory, MonologueFactory, UtteranceFactory

LIMIT = Mention._meta.get_field("note").max_length
TOO_LONG = f"A note may be at most {LIMIT} characters."


def api(user=None) -> APIClient:
    client = APIClient()
    if user:
        client.force_login(user)
    return client


@pytest.fixture
def mention(small_study, annotator):
    u1 = small_study["u1"]
    return services.mention_create(
        annotator=annotator,
        utterance=u1,
        start=22,
        end=24,
        text="it",
        object_ids=[small_study["tube"].id],
    ).mention


def url(mention) -> str:
    return f"/api/annotator/mentions/{mention.id}/"


def listing(small_study, user) -> dict:
    return api(user).get(f"/api/annotator/monologues/{small_study['monologue'].id}/mentions/")


def test_note_and_unsure_are_saved_and_listed(small_study, annotator, mention):
    response = api(annotator).patch(
        url(mention), {"note": "or the box?", "is_unsure": True}, format="json"
    )
    assert response.status_code == 200, response.content
    assert response.json()["mention"] | {"id": 0} == {
        "id": 0,
        "utterance": small_study["u1"].id,
        "start": 22,
        "end": 24,
        "text": "it",
        "is_topic": False,
        "note": "or the box?",
        "is_unsure": True,
        "suggested": False,
        "objects": [small_study["tube"].id],
    }
    mention.refresh_from_db()
    assert (mention.note, mention.is_unsure) == ("or the box?", True)
    [listed] = listing(small_study, annotator).json()["mentions"]
    assert (listed["note"], listed["is_unsure"]) == ("or the box?", True)
    # A note of exactly the limit, and clearing it again, are fine.
    assert (
        api(annotator).patch(url(mention), {"note": "x" * LIMIT}, format="json").status_code == 200
    )
    assert api(annotator).patch(url(mention), {"note": ""}, format="json").status_code == 200
    mention.refresh_from_db()
    assert mention.note == "" and mention.is_unsure


def test_a_too_long_note_is_400_with_the_limit_and_changes_nothing(annotator, mention):
    api(annotator).patch(url(mention), {"note": "first"}, format="json")
    n_actions = MentionAction.objects.count()
    response = api(annotator).patch(
        url(mention), {"note": "x" * (LIMIT + 1), "is_unsure": True}, format="json"
    )
    assert response.status_code == 400
    assert response.json() == {"note": [TOO_LONG]}
    mention.refresh_from_db()
    assert (mention.note, mention.is_unsure) == ("first", False)
    assert MentionAction.objects.count() == n_actions


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"note": "a\x00b"}, "note"),
        ({"note": 5 * [1]}, "note"),
        ({"is_unsure": "perhaps"}, "is_unsure"),
    ],
)
def test_a_note_or_flag_no_column_holds_is_400(annotator, mention, changes, field):
    response = api(annotator).patch(url(mention), changes, format="json")
    assert response.status_code == 400 and field in response.json()
    mention.refresh_from_db()
    assert (mention.note, mention.is_unsure) == ("", False)


def test_the_service_and_the_database_hold_the_note_to_its_limit(annotator, mention):
    with pytest.raises(ValidationError, match=TOO_LONG):
        services.mention_update(annotator=annotator, mention=mention, note="x" * (LIMIT + 1))
    mention.refresh_from_db()
    assert mention.note == ""
    # PostgreSQL refuses the value for its column type, SQLite for the check constraint.
    with pytest.raises((IntegrityError, DataError)), transaction.atomic():
        Mention.objects.filter(id=mention.id).update(note="x" * (LIMIT + 1))


def test_undo_and_redo_restore_the_note_and_the_flag(small_study, annotator, mention):
    client = api(annotator)
    client.patch(url(mention), {"note": "or the box?"}, format="json")
    client.patch(url(mention), {"is_unsure": True}, format="json")
    undo = f"/api/annotator/monologues/{small_study['monologue'].id}/undo/"
    redo = f"/api/annotator/monologues/{small_study['monologue'].id}/redo/"
    [state] = client.post(undo).json()["mentions"]
    assert (state["note"], state["is_unsure"]) == ("or the box?", False)
    [state] = client.post(undo).json()["mentions"]
    assert (state["note"], state["is_unsure"]) == ("", False)
    client.post(redo)
    [state] = client.post(redo).json()["mentions"]
    assert (state["note"], state["is_unsure"]) == ("or the box?", True)


def test_an_old_snapshot_without_note_restores_as_no_note(small_study, annotator, mention):
    """Actions logged before notes existed lack the keys; undoing one clears the note."""
    client = api(annotator)
    client.patch(url(mention), {"is_topic": True}, format="json")
    action = MentionAction.objects.latest("seq")
    for state in (action.before, action.after):
        del state["note"], state["is_unsure"]
    action.save()
    Mention.objects.filter(id=mention.id).update(note="later", is_unsure=True)
    undo = f"/api/annotator/monologues/{small_study['monologue'].id}/undo/"
    [state] = client.post(undo).json()["mentions"]
    assert (state["is_topic"], state["note"], state["is_unsure"]) == (False, "", False)


def test_a_submitted_monologue_keeps_its_notes(small_study, annotator, mention):
    services.submission_submit(annotator=annotator, monologue=small_study["monologue"])
    response = api(annotator).patch(url(mention), {"note": "late"}, format="json")
    assert response.status_code == 400 and "read-only" in response.json()["detail"]
    mention.refresh_from_db()
    assert mention.note == ""


def test_other_users_can_neither_set_nor_see_a_note(small_study, annotator, researcher, mention):
    api(annotator).patch(url(mention), {"note": "mine alone"}, format="json")
    other = AnnotatorFactory()
    assert api(other).patch(url(mention), {"note": "theirs"}, format="json").status_code == 404
    assert api(researcher).patch(url(mention), {"note": "theirs"}, format="json").status_code == 403
    assert api().patch(url(mention), {"note": "theirs"}, format="json").status_code == 403
    mention.refresh_from_db()
    assert mention.note == "mine alone"
    assert listing(small_study, other).json()["mentions"] == []
    page = Client()
    page.force_login(other)
    html = page.get("/annotate/small/m/m1/").content.decode()
    assert "mine alone" not in html


@pytest.fixture
def submitted_notes(small_study, annotator, mention):
    """Two annotators submitted m1; the first left a note and an unsure mark on "it"."""
    services.mention_update(
        annotator=annotator, mention=mention, note="=or the box?", is_unsure=True
    )
    services.submission_submit(annotator=annotator, monologue=small_study["monologue"])
    other = AnnotatorFactory(username="zed")
    u1 = small_study["u1"]
    services.mention_create(
        annotator=other,
        utterance=u1,
        start=22,
        end=24,
        text="it",
        object_ids=[small_study["box"].id],
    )
    services.submission_submit(annotator=other, monologue=small_study["monologue"])
    return small_study


def test_annotations_csv_carries_the_flag_and_the_note_neutralised(submitted_notes, annotator):
    out = io.StringIO()
    assert exports.write_annotations_csv(study=submitted_notes["study"], out=out) == 2
    rows = {row["annotator"]: row for row in csv.DictReader(io.StringIO(out.getvalue()))}
    mine = rows[annotator.username]
    assert (mine["text"], mine["unsure"], mine["note"]) == ("it", "true", "'=or the box?")
    assert (rows["zed"]["unsure"], rows["zed"]["note"]) == ("false", "")


def test_disagreement_page_shows_notes_to_researchers_only(submitted_notes, annotator, researcher):
    client = Client()
    client.force_login(researcher)
    html = client.get("/annotate/small/agreement/?show=all").content.decode()
    assert "=or the box?" in html and "unsure" in html
    # The filter keeps the items whose object a remark's mention links: "it" → tube, utterance 1.
    response = client.get("/annotate/small/agreement/?show=remarks")
    items = [item["object"] for item in response.context["items"]]
    assert items == ["tube"]
    [column] = [c for c in response.context["items"][0]["columns"] if c["remarks"]]
    assert column["annotator"] == annotator.username
    assert column["remarks"][0]["note"] == "=or the box?"
    client.force_login(annotator)
    assert client.get("/annotate/small/agreement/?show=all").status_code == 403
    assert client.get("/annotate/small/export/annotations.csv").status_code == 403


@pytest.fixture
def three_monologues(small_study):
    study = small_study["study"]
    for order in (2, 3):
        monologue = MonologueFactory(study=study, slug=f"m{order}", title=f"M{order}", order=order)
        UtteranceFactory(monologue=monologue, order=1, text="Look at it.")
    return {m.slug: m for m in study.monologues.all()}


def test_next_monologue_follows_the_order_skips_submitted_and_wraps(three_monologues, annotator):
    m = three_monologues

    def next_of(slug):
        found = selectors.next_monologue(annotator=annotator, monologue=m[slug])
        return found and found.slug

    assert [next_of(s) for s in ("m1", "m2", "m3")] == ["m2", "m3", "m1"]
    services.submission_submit(annotator=annotator, monologue=m["m2"])
    assert [next_of(s) for s in ("m1", "m2", "m3")] == ["m3", "m3", "m1"]
    services.submission_submit(annotator=annotator, monologue=m["m3"])
    assert next_of("m1") is None
    # Another annotator's submissions do not count for this one.
    assert selectors.next_monologue(annotator=AnnotatorFactory(), monologue=m["m1"]).slug == "m2"


def test_next_monologue_in_explicit_mode_is_an_assigned_one(three_monologues, annotator):
    study = three_monologues["m1"].study
    services.annotation_settings_update(study=study, max_topics=2, assignment_mode="explicit")
    services.assignments_replace(
        study=study,
        pairs=[(annotator.id, three_monologues[slug].id) for slug in ("m1", "m3")],
    )
    found = selectors.next_monologue(annotator=annotator, monologue=three_monologues["m1"])
    assert found.slug == "m3"


def test_submit_answers_with_the_next_monologue(three_monologues, annotator):
    client = api(annotator)
    response = client.post(f"/api/annotator/monologues/{three_monologues['m2'].id}/submit/")
    assert response.status_code == 200
    assert response.json()["state"] == "submitted"
    assert response.json()["next"] == {"title": "M3", "url": "/annotate/small/m/m3/"}
    client.post(f"/api/annotator/monologues/{three_monologues['m3'].id}/submit/")
    response = client.post(f"/api/annotator/monologues/{three_monologues['m1'].id}/submit/")
    assert response.json()["next"] is None
    # The page of a submitted monologue has the way on, too.
    page = Client()
    page.force_login(annotator)
    assert page.get("/annotate/small/m/m1/").context["data"]["next"] is None


def test_setup_page_in_every_annotator_mode_shows_everyone_assigned(small_study, researcher):
    AnnotatorFactory(username="ann-a")
    AnnotatorFactory(username="ann-b")
    client = Client()
    client.force_login(researcher)
    html = client.get("/annotate/small/manage/").content.decode()
    assert 'name="pair"' not in html  # no assignment boxes (the suggestions setting has one)
    assert html.count("✓ assigned") == 2  # two annotators, one monologue
    assert "Every annotator gets every monologue, as the table shows." in html
    # The explicit assignments stored are not lost, and show again in explicit mode.
    monologue = small_study["monologue"]
    annotator_a = selectors.annotator_users().get(username="ann-a")
    AssignmentFactory(annotator=annotator_a, monologue=monologue)
    assert (
        "The 1 explicit assignment(s) stored apply again"
        in client.get("/annotate/small/manage/").content.decode()
    )
    services.annotation_settings_update(
        study=small_study["study"],
        max_topics=2,
        assignment_mode=AnnotationSettings.AssignmentMode.EXPLICIT,
    )
    html = client.get("/annotate/small/manage/").content.decode()
    assert "✓ assigned" not in html
    assert html.count('name="pair"') == 2 and html.count(" checked> assigned") == 1
