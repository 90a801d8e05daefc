"""Writes of a participant's naturalness rating, and the choice of the source they rate."""

import random
from datetime import datetime

from django.db import IntegrityError, transaction
from django.utils import timezone

from survey.errors import StepError
from survey.models import RATING_MAX, RATING_MIN, Cell, Participant, Rating, State
from survey.rating_selectors import cell_offers, participant_offer, source_loads
from survey.selectors.participants import participant_seed
from survey.services.steps import step_advance, step_expect


def rating_source_pick(*, participant: Participant, cell: Cell, now: datetime) -> str:
    """Return the source the participant rates in cell: the least rated there so far.

    Counted like the cells themselves (valid completions plus live reservations), so every
    source of a cell is rated by as many participants as the others, give or take one; a tie
    is broken by the participant's seed. A source without a form in the cell is never picked.
    """
    offers = cell_offers(cell=cell)
    if not offers:
        raise StepError("This study is not open yet. Please try again later.")
    loads = source_loads(cell=cell, now=now)
    fewest = min(loads.get(o.source, 0) for o in offers)
    candidates = [o.source for o in offers if loads.get(o.source, 0) == fewest]
    return random.Random(participant_seed(participant, "rating-source")).choice(candidates)


def rating_problems(value: object) -> list[str]:
    """Return what is wrong with a rating (empty when it is valid)."""
    if not isinstance(value, int) or isinstance(value, bool):
        return [f"Choose a rating from {RATING_MIN} to {RATING_MAX}."]
    if not RATING_MIN <= value <= RATING_MAX:
        return [f"The rating must be between {RATING_MIN} and {RATING_MAX}."]
    return []


@transaction.atomic
def rating_record(*, participant: Participant, value: int) -> Rating:
    """Store the participant's rating of their continuation and move on to the attention check."""
    step_expect(participant, State.RATING)
    problems = rating_problems(value)
    if problems:
        raise StepError(" ".join(problems))
    offered = participant_offer(participant=participant)
    if offered is None:
        raise StepError("There is no continuation to rate here; please try again later.")
    continuation, offer = offered
    now = timezone.now()
    started = participant.step_started_at
    # The guarded move takes the participant's row first: a double click waits, then finds
    # the step answered, and the unique rating per participant backs it up.
    step_advance(participant, expected=State.RATING, to=State.ATTENTION, now=now)
    try:
        with transaction.atomic():
            return Rating.objects.create(
                participant=participant,
                source=offer.source,
                form=offer.form,
                target_slug=continuation.target.slug,
                sentence=offer.sentence,
                value=value,
                answered_at=now,
                seconds_taken=(now - started).total_seconds() if started else None,
            )
    except IntegrityError as error:
        raise StepError(
            "This step was already answered; nothing was changed.", current=True
        ) from error


@transaction.atomic
def rating_skip(*, participant: Participant) -> None:
    """Move on to the attention check when the participant's continuation lost its form.

    The researcher may take other forms while someone is at the rating: a source without a
    form there any more cannot be shown, and the participant must not be stuck on its page.
    """
    step_expect(participant, State.RATING)
    if participant_offer(participant=participant) is not None:
        raise StepError("Rate the continuation before you continue.")
    step_advance(participant, expected=State.RATING, to=State.ATTENTION)
