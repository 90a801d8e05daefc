"""The participant events endpoint: every field of every kind checked before anything is stored."""

import json

import pytest

from survey.models import Event
from survey.services.events import EVENT_FIELDS, MAX_EVENTS_BODY_BYTES
from tests.survey.factories import Walker

pytestmark = pytest.mark.django_db

# What listen.js and hotspots.js send.
LISTEN_EVENTS = [
    {"kind": "play", "t": 10, "utterance": 1},
    {"kind": "pause", "t": 900, "utterance": 1, "value": 0.89},
    {"kind": "play", "t": 1000, "utterance": 1},
    {"kind": "hidden", "t": 1500, "utterance": 1},
    {"kind": "visible", "t": 4000, "utterance": 1, "value": 2.5},
    {"kind": "ended", "t": 3000, "utterance": 1, "value": 2.8},
    {"kind": "error", "t": 3100, "utterance": 1},
]
QUESTION_EVENTS = [
    {"kind": "select", "t": 5, "object": "tube-1", "question": "q1"},
    {"kind": "unselect", "t": 9, "object": "tube-1", "question": "q2"},
]


def at_listen(study) -> Walker:
    walker = Walker(study)
    walker.consent()
    walker.memorise()
    return walker


def post(walker: Walker, body):
    data = body if isinstance(body, str | bytes) else json.dumps(body)
    return walker.client.post(walker.url("events"), data, content_type="application/json")


def test_every_kind_the_pages_send_has_its_fields():
    # The technical-problem event is written by the server alone, never taken from a page.
    assert set(EVENT_FIELDS) == set(Event.Kind.values) - {Event.Kind.TECHNICAL}


def test_the_pages_events_are_stored(demo_study):
    walker = at_listen(demo_study)
    response = post(walker, {"events": LISTEN_EVENTS})
    assert response.status_code == 200 and response.json() == {"stored": len(LISTEN_EVENTS)}
    walker.listen()
    response = post(walker, {"events": QUESTION_EVENTS})
    assert response.status_code == 200 and response.json() == {"stored": 2}
    stored = Event.objects.filter(kind="select").get()
    assert (stored.object_slug, stored.question, stored.step) == ("tube-1", "q1", "questions")
    assert Event.objects.filter(kind="visible").get().value == 2.5


def play(**fields):
    return {"events": [{"kind": "play", "t": 10, "utterance": 1, **fields}]}


HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    ("body", "status", "message"),
    [
        ("[" * 1000 + "]" * 1000, 400, "nested more than"),
        ('{"events": [' + "[" * 1000 + "]" * 1000 + "]}", 400, "nested more than"),
        (json.dumps(play(pad="x" * MAX_EVENTS_BODY_BYTES)), 413, "larger than"),
        ("{nope", 400, "not valid JSON"),
        ('{"events": [{"kind": "play", "t": NaN, "utterance": 1}]}', 400, "NaN"),
        ('{"events": [{"kind": "play", "t": ' + HUGE + ', "utterance": 1}]}', 400, "t must be"),
        ('{"events": [{"kind": "play", "t": 1e400, "utterance": 1}]}', 400, "t must be"),
        (
            '{"events": [{"kind": "pause", "t": 1, "utterance": 1, "value": ' + HUGE + "}]}",
            400,
            "value must be seconds",
        ),
        (
            '{"events": [{"kind": "play", "t": 1, "utterance": ' + HUGE + "}]}",
            400,
            "utterance must be between",
        ),
        (play(t=-1), 400, "t must be milliseconds"),
        (play(t=True), 400, "t must be milliseconds"),
        (play(t="10"), 400, "t must be milliseconds"),
        ({"events": [{"kind": "play", "utterance": 1}]}, 400, "t must be milliseconds"),
        (play(utterance=99), 400, "utterance must be between 1 and"),
        (play(utterance=1.0), 400, "utterance must be between"),
        (play(utterance=True), 400, "utterance must be between"),
        ({"events": [{"kind": "play", "t": 1}]}, 400, "a play event needs utterance"),
        ({"events": [{"kind": "ended", "t": 1, "utterance": 1}]}, 400, "needs value"),
        (play(object={"a": 1}), 400, "a play event has no field 'object'"),
        (play(object="<script>alert(1)</script>"), 400, "has no field 'object'"),
        (play(question="q1"), 400, "has no field 'question'"),
        (play(value=1.0), 400, "has no field 'value'"),
        (play(**{"x" * 60: 1}), 400, "has no field 'xxxxxx"),
        ({"events": [{"kind": ["play"], "t": 1}]}, 400, "kind ['play'] is not expected"),
        ({"events": [{"kind": "x" * 60, "t": 1}]}, 400, "is not expected at step listen"),
        ({"events": [{"kind": "select", "t": 1, "object": "box", "question": "q1"}]}, 400, "not"),
        ({"events": [{"kind": "hidden", "t": 1}, "play"]}, 400, "event 2: must be an object"),
        ({"events": []}, 400, "non-empty list"),
        ({"events": {"kind": "play"}}, 400, "non-empty list"),
        ({"events": [{"kind": "hidden", "t": 1}], "more": 1}, 400, "The body must be"),
        ([1, 2], 400, "The body must be"),
        ({"events": [{"kind": "hidden", "t": 1}] * 101}, 400, "At most 100 events"),
    ],
)
def test_a_bad_listen_batch_is_refused_with_the_reason(demo_study, body, status, message):
    walker = at_listen(demo_study)
    response = post(walker, body)
    assert response.status_code == status, response.content
    assert message in response.json()["error"]
    assert Event.objects.count() == 0


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ({"question": "q3"}, "question 'q3' is not q1 or q2"),
        ({"question": ["q1"]}, "question ['q1'] is not q1 or q2"),
        ({"question": None}, "needs question"),
        ({"object": "t" * 51}, "unknown object 'tttt"),
        ({"object": "tube-1\x00"}, "unknown object 'tube-1\\x00'"),
        ({"object": {"a": 1}}, "unknown object {'a': 1}"),
        ({"object": "<script>"}, "unknown object '<script>'"),
        ({"object": "ufo"}, "unknown object 'ufo'"),
        ({"utterance": 1}, "has no field 'utterance'"),
    ],
)
def test_a_bad_click_is_refused_with_the_reason(demo_study, event, message):
    walker = at_listen(demo_study)
    walker.listen()
    body = {"events": [QUESTION_EVENTS[0], {**QUESTION_EVENTS[1], **event}]}
    response = post(walker, body)
    assert response.status_code == 400, response.content
    assert message in response.json()["error"]
    assert "event 2:" in response.json()["error"] and "event 1:" not in response.json()["error"]
    assert Event.objects.count() == 0  # the good event of a bad batch is not stored either


def test_a_batch_of_many_faults_reports_a_bounded_list(demo_study):
    walker = at_listen(demo_study)
    response = post(walker, {"events": [{"kind": "play", "t": -1, "utterance": 0}] * 100})
    assert response.status_code == 400
    error = response.json()["error"]
    assert "event 10:" in error and "event 11:" not in error and "(180 more problems.)" in error
