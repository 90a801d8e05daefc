"""Formula injection: every survey export neutralises text cells; survey_import reads them back."""

import csv
import io

import pytest
from django.core.management import call_command
from django.urls import reverse
from django.utils import timezone

from survey.models import Event, Participant
from survey.services.imports import participants_import
from tests.survey.factories import Walker, prolific_codes

pytestmark = pytest.mark.django_db

IDS = ["=x", "-3", "+1", "@me", "'=q", "''-r", "'plain", '=HYPERLINK("http://x")']


def _download(client, study, kind):
    response = client.get(reverse("survey:export", args=[study.slug, kind]))
    assert response.status_code == 200
    return list(csv.DictReader(io.StringIO(response.content.decode(), newline="")))


def _rows(study):
    monologue = study.monologues.order_by("order").first().slug
    return [
        {
            "participant": pid,
            "monologue": monologue,
            "prefix": "1",
            "q1": "tube-1",
            "q2": "tube-1;tube-2",
            "attention_passed": "true",
        }
        for pid in IDS
    ]


def test_participants_export_neutralises_demographics_and_ids(demo_study, client, researcher):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    walker.complete("?PROLIFIC_PID=pid0")
    Participant.objects.filter(pk=walker.participant.pk).update(
        native_language='=HYPERLINK("http://evil","x")',
        gender="\t=1+1",
        hit_id="@SUM(1)",
        completion_code="+cmd",
        age=30,
    )
    participants_import(study=demo_study, rows=_rows(demo_study)[:2])
    client.force_login(researcher)
    rows = _download(client, demo_study, "participants")
    completed = rows[0]
    assert completed["native_language"] == '\'=HYPERLINK("http://evil","x")'
    assert completed["gender"] == "'\t=1+1" and completed["hit_id"] == "'@SUM(1)"
    assert completed["completion_code"] == "'+cmd"
    assert completed["age"] == "30" and completed["worker_id"] == "pid0"
    assert float(completed["seconds_played"]) >= 0
    assert [r["participant"] for r in rows[1:]] == ["'=x", "'-3"]
    assert [r["worker_id"] for r in rows[1:]] == ["'=x", "'-3"]


def test_events_export_neutralises_text_and_keeps_numbers(demo_study, client, researcher):
    walker = Walker(demo_study)
    walker.consent()
    Event.objects.create(
        participant=walker.participant,
        step="listen",
        kind="-ended",
        object_slug="=evil",
        utterance=1,
        value=-2.5,
        client_ms=-10,
        server_at=timezone.now(),
    )
    client.force_login(researcher)
    row = next(r for r in _download(client, demo_study, "events") if r["kind"] == "'-ended")
    assert row["object"] == "'=evil"
    assert (row["value"], row["utterance"]) == ("-2.5", "1")
    assert float(row["client_ms"]) == -10


def test_responses_export_round_trips_through_survey_import(demo_study, client, tmp_path):
    participants_import(study=demo_study, rows=_rows(demo_study))
    path = tmp_path / "responses.csv"
    call_command(
        "survey_export", demo_study.slug, "responses", "--out", str(path), stderr=io.StringIO()
    )
    written = list(csv.DictReader(path.open(newline="", encoding="utf-8")))
    assert [r["participant"] for r in written] == [
        "'=x", "'-3", "'+1", "'@me", "''=q", "'''-r", "'plain",
        "'=HYPERLINK(\"http://x\")",
    ]  # fmt: skip
    assert {r["prefix"] for r in written} == {"1"} and {r["q2"] for r in written} == {
        "tube-1;tube-2"
    }
    Participant.objects.filter(study=demo_study).delete()
    call_command("survey_import", demo_study.slug, str(path), stdout=io.StringIO())
    back = Participant.objects.filter(study=demo_study).order_by("pk")
    assert [p.worker_id for p in back] == IDS


def test_ratings_export_neutralises_imported_ids_and_keeps_ratings_numbers(
    demo_study, client, researcher
):
    from survey.models import Rating

    participants_import(study=demo_study, rows=_rows(demo_study)[:3])
    for value, participant in enumerate(Participant.objects.order_by("pk"), start=1):
        Rating.objects.create(
            participant=participant,
            source="rfs_tree",
            form="that_N",
            target_slug="tube-1",
            sentence="Now put that tube in the holder.",
            value=value,
            answered_at=timezone.now(),
        )
    client.force_login(researcher)
    rows = _download(client, demo_study, "ratings")
    assert [r["participant"] for r in rows] == ["'=x", "'-3", "'+1"]
    assert [r["rating"] for r in rows] == ["1", "2", "3"]
