"""Moves of a participant from one step to the next, guarded against a step answered twice."""

import math
from datetime import datetime
from typing import Any

from django.utils import timezone

from survey.errors import StepError
from survey.models import Participant

# A request takes a moment to travel; a client whose timer fired on time must not be refused.
CLOCK_TOLERANCE_SECONDS = 1.0
# Audio decoders and players differ by a few per cent in speed and in where they start.
LISTEN_FRACTION = 0.9


def seconds_since(start: datetime | None, now: datetime) -> float:
    """Return the seconds from start to now (infinite without a start)."""
    return (now - start).total_seconds() if start else math.inf


def step_advance(participant: Participant, *, expected: str, to: str, **fields: Any) -> None:
    """Move participant from state expected to state to, or raise StepError if it moved on."""
    now = fields.pop("now", None) or timezone.now()
    step_times = {**participant.step_times, to: now.isoformat()}
    updated = Participant.objects.filter(pk=participant.pk, state=expected).update(
        state=to, step_started_at=now, step_times=step_times, last_seen_at=now, **fields
    )
    if updated != 1:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    participant.state = to
    participant.step_started_at = now
    participant.step_times = step_times
    for name, value in fields.items():
        setattr(participant, name, value)


def step_expect(participant: Participant, state: str) -> None:
    """Raise StepError unless participant is at state (a second tab posted the step already)."""
    if participant.state != state:
        raise StepError("This step was already answered; nothing was changed.", current=True)
