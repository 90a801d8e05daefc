"""Writes of the events a participant's pages log (audio and clicks), and the checks of a batch."""

from collections.abc import Iterable
from typing import Any

from django.db import transaction
from django.utils import timezone

from survey.errors import StepError, Withdrawn, shown
from survey.models import (
    FINISHED_STATES,
    RATING_MAX,
    RATING_MIN,
    Event,
    Participant,
    Question,
    State,
)
from survey.selectors.steps import listening, scene_object_slugs

MAX_EVENTS_PER_POST = 100
# A page sends its events with fetch(keepalive), which browsers cap at 64 KB per request.
MAX_EVENTS_BODY_BYTES = 64 * 1024
MAX_EVENTS_PER_PARTICIPANT = 5000
EVENT_STEPS = {
    State.LISTEN: {"play", "pause", "ended", "hidden", "visible", "error"},
    State.RATING: {"rate", "hidden", "visible"},
}
QUESTION_EVENTS = {"select", "unselect", "none", "none-off", "hidden", "visible"}
# The fields each kind of event carries besides kind and t (required when True), as the pages
# send them: listen.js logs the utterance (the played recording) and the seconds played or
# hidden, hotspots.js the question and the object clicked (none for "none of these").
EVENT_FIELDS: dict[str, dict[str, bool]] = {
    Event.Kind.PLAY: {"utterance": True},
    Event.Kind.PAUSE: {"utterance": True, "value": True},
    Event.Kind.ENDED: {"utterance": True, "value": True},
    Event.Kind.ERROR: {"utterance": True},
    Event.Kind.HIDDEN: {"utterance": False},
    Event.Kind.VISIBLE: {"utterance": False, "value": True},
    Event.Kind.SELECT: {"question": True, "object": True},
    Event.Kind.UNSELECT: {"question": True, "object": True},
    Event.Kind.NONE: {"question": True},
    Event.Kind.NONE_OFF: {"question": True},
    # rating.js: the point of the scale chosen, as it is chosen.
    Event.Kind.RATE: {"value": True},
}
# A page open for a day is already far beyond any participation.
MAX_EVENT_SECONDS = 24 * 3600
MAX_EVENT_PROBLEMS = 20


def _number_in(value: Any, low: float, high: float) -> bool:
    # Exact for any int (no float conversion to overflow); NaN and infinities fail the range.
    return isinstance(value, int | float) and not isinstance(value, bool) and low <= value <= high


def _event_problems(event: Any, *, step: str, prefix: int, slugs: set[str]) -> list[str]:
    """Return what is wrong with one client event (empty when it can be stored)."""
    if not isinstance(event, dict):
        return ["must be an object."]
    kind = event.get("kind")
    allowed = (
        QUESTION_EVENTS if step == State.QUESTIONS else EVENT_STEPS.get(step, {"hidden", "visible"})
    )
    if not isinstance(kind, str) or kind not in allowed:
        return [f"kind {shown(kind)} is not expected at step {step}."]
    fields = EVENT_FIELDS[kind]
    problems = []
    unexpected = sorted(shown(name) for name in event if name not in {"kind", "t", *fields})
    if unexpected:
        problems.append(f"a {kind} event has no field {', '.join(unexpected)}.")
    problems += [
        f"a {kind} event needs {name}."
        for name, required in fields.items()
        if required and event.get(name) is None
    ]
    if not _number_in(event.get("t"), 0, MAX_EVENT_SECONDS * 1000):
        problems.append(f"t must be milliseconds between 0 and {MAX_EVENT_SECONDS * 1000}.")
    value, utterance = event.get("value"), event.get("utterance")
    if kind == Event.Kind.RATE:
        if value is not None and (
            not isinstance(value, int)
            or isinstance(value, bool)
            or not RATING_MIN <= value <= RATING_MAX
        ):
            problems.append(
                f"a rate event's value must be a point from {RATING_MIN} to {RATING_MAX}."
            )
    elif value is not None and not _number_in(value, 0, MAX_EVENT_SECONDS):
        problems.append(f"value must be seconds between 0 and {MAX_EVENT_SECONDS}.")
    if utterance is not None and (
        not isinstance(utterance, int)
        or isinstance(utterance, bool)
        or not 1 <= utterance <= prefix
    ):
        problems.append(f"utterance must be between 1 and {prefix} (the utterances played).")
    question, obj = event.get("question"), event.get("object")
    if question is not None and question not in Question.values:
        problems.append(f"question {shown(question)} is not q1 or q2.")
    if obj is not None and (not isinstance(obj, str) or obj not in slugs):
        problems.append(f"unknown object {shown(obj)}.")
    return problems


def event_problems(*, participant: Participant, events: Any, slugs: Iterable[str]) -> list[str]:
    """Return what is wrong with a batch of client events (empty when all are valid)."""
    if not isinstance(events, list) or not events:
        return ["events must be a non-empty list."]
    if len(events) > MAX_EVENTS_PER_POST:
        return [f"At most {MAX_EVENTS_PER_POST} events per request."]
    # The utterances of the study the participant can have heard: those of their cell's prefix.
    prefix = participant.cell.prefix if participant.cell else 0
    known = set(slugs)
    problems = [
        f"event {i}: {problem}"
        for i, event in enumerate(events, start=1)
        for problem in _event_problems(event, step=participant.state, prefix=prefix, slugs=known)
    ]
    if not problems and participant.state == State.LISTEN:
        problems = _replay_problems(participant, events)
    if len(problems) > MAX_EVENT_PROBLEMS:
        more = len(problems) - MAX_EVENT_PROBLEMS
        problems = [*problems[:MAX_EVENT_PROBLEMS], f"({more} more problems.)"]
    return problems


def _replay_problems(participant: Participant, events: list[dict]) -> list[str]:
    """Return a refusal for each play of the batch that the study's replay policy forbids."""
    problems = []
    for i, event in enumerate(events):
        if event["kind"] != Event.Kind.PLAY:
            continue
        before = [(e["kind"], e.get("utterance")) for e in events[:i]]
        heard = listening(participant=participant, pending=before)
        if not heard.may_play:
            times = "once" if heard.heard == 1 else f"{heard.heard} times"
            problems.append(
                f"event {i + 1}: the recording was heard to its end {times}, and the study's "
                "replay policy allows no further play."
            )
    return problems


@transaction.atomic
def events_record(*, participant: Participant, events: Any) -> int:
    """Store a batch of the participant's client events (audio and clicks); return the count."""
    if participant.state in FINISHED_STATES:
        raise StepError("The study is finished; no more events are recorded.")
    # Two batches at once must not both pass the replay policy on the same count of runs, and
    # an erasure of the participant must not leave a batch behind: the row lock orders them.
    locked = Participant.objects.select_for_update().filter(pk=participant.pk).values_list("pk")
    if locked.first() is None:
        raise Withdrawn()
    # Only an event that names an object is checked against the objects: audio events name none.
    names_objects = not isinstance(events, list) or any(
        not isinstance(event, dict) or event.get("object") is not None for event in events
    )
    slugs = scene_object_slugs(study=participant.study) if names_objects else []
    problems = event_problems(participant=participant, events=events, slugs=slugs)
    if problems:
        raise StepError(" ".join(problems))
    if participant.events.count() + len(events) > MAX_EVENTS_PER_PARTICIPANT:
        raise StepError("Too many events for one participant.")
    now = timezone.now()
    rows = [
        Event(
            participant=participant,
            step=participant.state,
            kind=event["kind"],
            question=event.get("question") or "",
            object_slug=event.get("object") or "",
            utterance=event.get("utterance"),
            value=event.get("value"),
            client_ms=event["t"],
            server_at=now,
        )
        for event in events
    ]
    Event.objects.bulk_create(rows)
    return len(rows)
