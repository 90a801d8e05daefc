"""Writes of a study's Prolific link that need no call to Prolific: the token and the set-up."""

import string
from decimal import Decimal

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import transaction
from django.utils import timezone

from studies.models import Study
from survey.prolific.models import Decision, ProlificAction, ProlificLink
from survey.prolific.secrets import TokenKeyMissing, token_encrypt
from survey.prolific.selectors import prolific_link_for

TOKEN_MAX = 200
DESCRIPTION_MAX = 4000
MINUTES_MAX = 600
# Prolific's lowest hourly pay, in pence (or cents) an hour: £6 (it recommends £9).
PAY_PER_HOUR_MIN = 600


class ProlificSetupError(ValidationError):
    """The Prolific set-up or a request on it is refused; nothing was written or sent."""


def action_log(link: ProlificLink, kind: str, detail: str, *, count: int = 0, user=None) -> None:
    """Note in the link's log what the app did (never a token, never a participant's id)."""
    ProlificAction.objects.create(link=link, kind=kind, detail=detail[:500], count=count, user=user)


def link_locked(study: Study) -> ProlificLink:
    """Return the study's link locked for this transaction, made if there is none."""
    link = ProlificLink.objects.select_for_update().filter(study=study).first()
    if link is None:
        link = prolific_link_for(study=study)
        link.save()
    return link


@transaction.atomic
def prolific_token_store(
    *, study: Study, token: str, user: AbstractBaseUser | None
) -> ProlificLink:
    """Store the researcher's Prolific API token encrypted; it is never shown again."""
    token = token.strip()
    if not token:
        raise ProlificSetupError("Paste the API token from Prolific (Settings, API tokens).")
    if len(token) > TOKEN_MAX or any(c not in string.printable or c.isspace() for c in token):
        raise ProlificSetupError(
            f"That is not a Prolific API token: one is a single word of at most {TOKEN_MAX} "
            "letters, digits and signs, without spaces."
        )
    try:
        encrypted = token_encrypt(token)
    except TokenKeyMissing as error:
        raise ProlificSetupError(str(error)) from None
    link = link_locked(study)
    replaced = bool(link.token_encrypted)
    link.token_encrypted = encrypted
    link.token_set_at = timezone.now()
    link.save(update_fields=["token_encrypted", "token_set_at"])
    action_log(
        link, ProlificAction.Kind.TOKEN, "Token replaced." if replaced else "Token set.", user=user
    )
    return link


@transaction.atomic
def prolific_token_remove(*, study: Study, user: AbstractBaseUser | None) -> None:
    """Forget the study's Prolific token: the app stops calling Prolific for it."""
    link = ProlificLink.objects.select_for_update().filter(study=study).first()
    if link is None or not link.token_encrypted:
        raise ProlificSetupError("This study has no Prolific token to remove.")
    link.token_encrypted = ""
    link.token_set_at = None
    link.save(update_fields=["token_encrypted", "token_set_at"])
    action_log(link, ProlificAction.Kind.TOKEN, "Token removed.", user=user)


@transaction.atomic
def prolific_setup_update(
    *,
    study: Study,
    user: AbstractBaseUser | None,
    name: str,
    description: str,
    reward: Decimal,
    bonus: Decimal,
    estimated_minutes: int,
    excluded_action: str,
    technical_action: str,
) -> ProlificLink:
    """Store what the Prolific study asks and pays, and what the app does with excluded ones."""
    problems: dict[str, list[str]] = {}

    def problem(field: str, message: str) -> None:
        problems.setdefault(field, []).append(message)

    name, description = name.strip(), description.strip()
    if not name or len(name) > 120:
        problem("name", "Give the title participants see on Prolific (at most 120 characters).")
    if not description or len(description) > DESCRIPTION_MAX:
        problem(
            "description",
            f"Describe the study for participants (at most {DESCRIPTION_MAX} characters).",
        )
    if not 1 <= estimated_minutes <= MINUTES_MAX:
        problem("estimated_minutes", f"The estimate is 1 to {MINUTES_MAX} minutes.")
    reward_minor, bonus_minor = round(reward * 100), round(bonus * 100)
    if not 1 <= reward_minor <= 100_000:
        problem("reward", "The reward is at least 0.01 and at most 1000.00.")
    elif (
        1 <= estimated_minutes <= MINUTES_MAX
        and reward_minor * 60 < PAY_PER_HOUR_MIN * estimated_minutes
    ):
        least = Decimal(PAY_PER_HOUR_MIN * estimated_minutes) / 60 / 100
        problem(
            "reward",
            f"Prolific pays at least 6.00 an hour: for {estimated_minutes} minutes the reward is "
            f"at least {least.quantize(Decimal('0.01'), rounding='ROUND_UP')}.",
        )
    if not 0 <= bonus_minor <= 100_000:
        problem("bonus", "The bonus is 0 (none) to 1000.00.")
    for field, value in (
        ("excluded_action", excluded_action),
        ("technical_action", technical_action),
    ):
        if value not in Decision.values:
            problem(field, "Choose one of the listed actions.")
    if problems:
        raise ProlificSetupError(problems)
    link = link_locked(study)
    link.name, link.description = name, description
    link.reward_minor, link.bonus_minor = reward_minor, bonus_minor
    link.estimated_minutes = estimated_minutes
    link.excluded_action, link.technical_action = excluded_action, technical_action
    link.save()
    action_log(link, ProlificAction.Kind.SETUP, "Recruitment settings saved.", user=user)
    return link
