"""The SQL statements of a whole participant flow, pinned per step so that a regression fails."""

import re
from urllib.parse import urlsplit

import pytest
from django.db import connection
from django.test import Client
from django.test.utils import CaptureQueriesContext

from survey.models import Cell, State
from survey.services.cells import cells_sync
from tests.survey.factories import PROLIFIC_CODES, SurveySettingsFactory

pytestmark = pytest.mark.django_db

ENTRY_RE = re.compile(r'name="entry" value="([^"]+)"')
EVENTS = (
    '{"events": [{"kind": "play", "t": 1, "utterance": 1}, '
    '{"kind": "ended", "t": 2000, "utterance": 1, "value": 2.0}]}'
)

# Every request of a flow from Prolific as benchmarks/burst.py sends it, the two question pages
# and the two answers summed: 77 statements (96 before the burst round). BEGIN, COMMIT and
# SAVEPOINT count, each a round trip to the database; inside the test's own transaction a
# transaction becomes a savepoint, and the throttle's upsert (its own transaction without a
# savepoint) loses its BEGIN and COMMIT, which the server's 79 statements per flow include.
STATEMENTS = {
    "entry": 4,  # the entry throttle's read and upsert, the study, the repeat check
    "consent": 12,  # study; in one transaction: repeat, status, the row (savepoint), version,
    # the locked cells, their loads, the step
    "memorise page": 3,  # participant, scene, objects
    "memorise": 4,
    "listen page": 9,  # participant, heard, steps (2), recording, files?, files, scene, objects
    "events": 7,  # participant, lock, heard, count, insert
    "listen": 4,
    "question page": 8,  # participant, choice so far, scene, objects
    "answer": 12,  # participant, guarded update, object slugs, insert
    "attention page": 2,
    "attention": 5,
    "demographics page": 1,
    "demographics": 5,
    "finish page": 1,
}


def flow_statements(study, worker: str) -> dict[str, int]:
    """Take the whole survey as one participant from Prolific; count the statements per step."""
    client = Client()
    counts = dict.fromkeys(STATEMENTS, 0)

    def send(step: str, url: str, data=None, content_type=None):
        with CaptureQueriesContext(connection) as queries:
            if data is None:
                response = client.get(url)
            elif content_type:
                response = client.post(url, data, content_type=content_type)
            else:
                response = client.post(url, data)
        counts[step] += len(queries)
        assert response.status_code in (200, 302), (step, response.status_code)
        return response

    entry = send("entry", f"/s/{study.slug}/?PROLIFIC_PID={worker}&STUDY_ID=s&SESSION_ID=x")
    signed = ENTRY_RE.search(entry.content.decode()).group(1)
    response = send("consent", f"/s/{study.slug}/consent/", {"entry": signed, "decision": "agree"})
    url = urlsplit(response["Location"]).path
    base = url.rsplit("/", 2)[0] + "/"
    send("memorise page", url)
    url = send("memorise", url, {})["Location"]
    send("listen page", url)
    send("events", base + "events/", EVENTS, "application/json")
    url = send("listen", url, {})["Location"]
    for _ in range(2):
        send("question page", url)
        objects = ["tube-1", "box"] if url.endswith("q2/") else ["tube-1"]
        url = send("answer", url, {"object": objects})["Location"]
    send("attention page", url)
    url = send("attention", url, {"choice": 0})["Location"]
    send("demographics page", url)
    about = {"age": 30, "gender": "female", "native_language": "English"}
    assert "cc=" in send("demographics", url, about)["Location"]
    send("finish page", base + "finish/")
    return counts


def _without_waits(study) -> None:
    """Give the study Prolific codes and no minimum times, as the benchmark's study has."""
    SurveySettingsFactory(study=study, memorise_seconds=0, **PROLIFIC_CODES)
    cells_sync(study=study)
    Cell.objects.filter(study=study).update(audio_seconds=0)


def test_a_whole_participant_flow_makes_the_pinned_statements(demo_study):
    _without_waits(demo_study)
    # The first consent to a wording numbers it; every later participant finds its version.
    flow_statements(demo_study, "first")
    counts = flow_statements(demo_study, "second")
    assert counts == STATEMENTS, {k: v for k, v in counts.items() if v != STATEMENTS[k]}
    assert sum(counts.values()) == 77
    assert demo_study.survey_participants.filter(state=State.COMPLETED).count() == 2


def test_the_look_up_by_token_refuses_another_studys_slug(demo_study):
    from studies.models import Study
    from survey.selectors.participants import participant_by_token

    _without_waits(demo_study)
    flow_statements(demo_study, "looked-up")
    participant = demo_study.survey_participants.get()
    other = Study.objects.create(slug="another-study", title="Another")
    # The token alone finds the row: the study's slug is checked after it.
    found = participant_by_token(slug=demo_study.slug, token=participant.token)
    assert found == participant and found.cell.monologue_id and found.study.survey_settings
    assert participant_by_token(slug=other.slug, token=participant.token) is None
    assert participant_by_token(slug=demo_study.slug, token="not-a-token") is None
