"""A study linked to the fake Prolific server, and participants who take part in both."""

import secrets
from datetime import timedelta
from decimal import Decimal

from django.utils import timezone

from survey.models import Cell, Participant, State
from survey.prolific.fake import FakeProlific
from survey.prolific.models import ProlificLink
from survey.prolific.setup import prolific_setup_update, prolific_token_store
from survey.services.cells import cells_sync
from tests.factories import MonologueFactory, StudyFactory, UtteranceFactory
from tests.survey.factories import PROLIFIC_CODES, SurveySettingsFactory, prolific_codes


def study_with_cells(*, cells: int = 2, target: int = 3, slug: str | None = None):
    """Return a live study of `cells` one-utterance monologues, `target` completes per cell."""
    study = StudyFactory(**({"slug": slug} if slug else {}))
    for _ in range(cells):
        UtteranceFactory(monologue=MonologueFactory(study=study), order=1)
    SurveySettingsFactory(study=study, target_per_cell=target)
    prolific_codes(study)
    cells_sync(study=study)
    return study


def linked(study, fake: FakeProlific, **setup):
    """Give study the fake's token and recruitment settings that Prolific accepts."""
    prolific_token_store(study=study, token=fake.token, user=None)
    fields = {
        "name": "Which object is meant?",
        "description": "Look at a scene, listen to a short recording and click the objects meant.",
        "reward": Decimal("1.50"),
        "bonus": Decimal("0"),
        "estimated_minutes": 10,
        "excluded_action": "approve",
        "technical_action": "return",
        **setup,
    }
    return prolific_setup_update(study=study, user=None, **fields)


def take_part(fake: FakeProlific, study, outcome: str = "valid", *, cell: Cell | None = None):
    """A Prolific participant joins on Prolific and ends in the app as outcome.

    outcome: valid, excluded, technical (each sent back with its code, awaiting review), active
    (still in the study, reservation live), expired (reservation lapsed, still active on
    Prolific). Returns (participant, submission).
    """
    link = ProlificLink.objects.get(study=study)
    pid = secrets.token_hex(12)
    submission = fake.join(link.prolific_study_id, pid)
    cell = cell or Cell.objects.filter(study=study, active=True).order_by("pk").first()
    now = timezone.now()
    fields = {
        "study": study,
        "token": secrets.token_urlsafe(32)[:43],
        "platform": Participant.Platform.PROLIFIC,
        "worker_id": pid,
        "platform_study_id": link.prolific_study_id,
        "platform_session_id": submission["id"],
        "cell": cell,
        "consent_at": now,
    }
    code = {
        "valid": PROLIFIC_CODES["prolific_code_valid"],
        "excluded": PROLIFIC_CODES["prolific_code_excluded"],
        "technical": PROLIFIC_CODES["prolific_code_technical"],
    }.get(outcome)
    if outcome in ("valid", "excluded"):
        fields |= {
            "state": State.COMPLETED,
            "attention_passed": outcome == "valid",
            "completion_code": secrets.token_hex(8),
            "completed_at": now,
            "prolific_code": code,
        }
    elif outcome == "technical":
        fields |= {
            "state": State.TECHNICAL_PROBLEM,
            "completion_code": secrets.token_hex(8),
            "prolific_code": code,
            "cell": None,
        }
    else:
        minutes = 10 if outcome == "active" else -10
        fields |= {"state": State.LISTEN, "reserved_until": now + timedelta(minutes=minutes)}
    participant = Participant.objects.create(**fields)
    if code:
        fake.submit(submission["id"], code)
    return participant, submission


def fill_cells(fake, study, per_cell: int) -> list:
    """Let per_cell valid participants complete in every active cell."""
    return [
        take_part(fake, study, "valid", cell=cell)
        for cell in Cell.objects.filter(study=study, active=True).order_by("pk")
        for _ in range(per_cell)
    ]
