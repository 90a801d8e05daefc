"""Writes of a study's Prolific link: the token, the set-up, and the work on Prolific it queues.

Every call to Prolific goes through survey.prolific.client (retried, errors in plain words);
every call is safe to make again: a draft is found again by its internal name, a submission is
acted on only while Prolific says it awaits review, a bonus batch is paid once, and places are
added only for what the cells still lack.
"""

import hashlib
import hmac
import logging
import string
from datetime import timedelta
from decimal import Decimal
from typing import Any

from django.conf import settings as project_settings
from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import transaction
from django.utils import timezone
from django_tasks import task

from studies.computations import (
    STALLED_WHY,
    computation_claim,
    computation_heartbeat,
    progress_writer,
    stalled,
)
from studies.models import Computation, Study
from survey.models import Cell
from survey.prolific.client import ProlificClient, ProlificError
from survey.prolific.models import (
    ID_LENGTH,
    Decision,
    ProlificAction,
    ProlificLink,
    ProlificSubmission,
    ProlificTask,
)
from survey.prolific.secrets import TokenKeyMissing, token_decrypt, token_encrypt
from survey.prolific.selectors import (
    EXCLUDED,
    HOLDING,
    RECRUITING,
    TECHNICAL,
    VALID,
    cells_shortfall,
    prolific_link_for,
    prolific_outcomes,
    prolific_token_set,
)
from survey.selectors import prolific_codes_missing, survey_settings_for

TOKEN_MAX = 200
DESCRIPTION_MAX = 4000
MINUTES_MAX = 600
# Prolific's lowest hourly pay, in pence (or cents) an hour: £6 (it recommends £9).
PAY_PER_HOUR_MIN = 600
REJECTION_MESSAGE = (
    "Thank you for taking part. Your submission is rejected because the study's check was not "
    "passed, as the study's description says; if you think this is wrong, please message us."
)
RETURN_REASONS = [
    "The recording could not be played on your device, so the study could not be completed; "
    "please return your submission so that it does not count against you."
]
KIND_WORDS = {
    ProlificTask.Kind.CREATE: "Creating the draft",
    ProlificTask.Kind.PUBLISH: "Publishing",
    ProlificTask.Kind.REVIEW: "Reviewing",
}

logger = logging.getLogger(__name__)


class ProlificSetupError(ValidationError):
    """The Prolific set-up or a request on it is refused; nothing was written or sent."""


def _log(link: ProlificLink, kind: str, detail: str, *, count: int = 0, user=None) -> None:
    ProlificAction.objects.create(link=link, kind=kind, detail=detail[:500], count=count, user=user)


def _link_locked(study: Study) -> ProlificLink:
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
    link = _link_locked(study)
    replaced = bool(link.token_encrypted)
    link.token_encrypted = encrypted
    link.token_set_at = timezone.now()
    link.save(update_fields=["token_encrypted", "token_set_at"])
    _log(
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
    _log(link, ProlificAction.Kind.TOKEN, "Token removed.", user=user)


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
    link = _link_locked(study)
    link.name, link.description = name, description
    link.reward_minor, link.bonus_minor = reward_minor, bonus_minor
    link.estimated_minutes = estimated_minutes
    link.excluded_action, link.technical_action = excluded_action, technical_action
    link.save()
    _log(link, ProlificAction.Kind.SETUP, "Recruitment settings saved.", user=user)
    return link


def prolific_tasks_stalled_fail() -> int:
    """Mark failed every Prolific task left running by a worker that is gone."""
    return ProlificTask.objects.filter(stalled()).update(
        status=Computation.Status.FAILED,
        error=f"The work on Prolific {STALLED_WHY} Start it again: what was done is kept.",
        finished_at=timezone.now(),
    )


def _task_problems(link: ProlificLink, kind: str) -> list[str]:
    """Return why kind cannot be started on link now (empty: it can)."""
    if not prolific_token_set(link):
        return ["Paste a Prolific API token on the survey settings page first."]
    if (
        ProlificTask.objects.filter(
            link=link, status__in=[Computation.Status.QUEUED, Computation.Status.RUNNING]
        )
        .exclude(scheduled_for__isnull=False, status=Computation.Status.QUEUED)
        .exists()
    ):
        return ["The app is already working on Prolific for this study; wait until it is done."]
    settings = survey_settings_for(study=link.study)
    if kind == ProlificTask.Kind.CREATE:
        problems = []
        if link.prolific_study_id:
            problems.append("This study already has its Prolific study.")
        if not settings.prolific_completion_url:
            problems.append("The Prolific entry is off: set the Prolific completion URL.")
        if prolific_codes_missing(settings=settings) or not (
            settings.prolific_code_excluded and settings.prolific_code_technical
        ):
            problems.append(
                "Set the three Prolific completion codes (completed, excluded, technical problem)."
            )
        if not link.reward_minor or not link.description:
            problems.append("Save the recruitment settings (title, description, reward) first.")
        if not Cell.objects.filter(study=link.study, active=True).exists():
            problems.append("The study has no condition cells yet: add its monologues.")
        return problems
    if not link.prolific_study_id:
        return ["Create the draft study on Prolific first."]
    if kind == ProlificTask.Kind.PUBLISH and link.status not in ("", "UNPUBLISHED"):
        return ["The Prolific study is already published."]
    return []


@transaction.atomic
def prolific_task_queue(
    *, study: Study, kind: str, user: AbstractBaseUser | None, study_url: str = ""
) -> ProlificTask:
    """Queue kind (create, publish, review) for a worker; refuse now what it could not do."""
    prolific_tasks_stalled_fail()
    if kind not in ProlificTask.Kind.values:
        raise ProlificSetupError("Unknown work on Prolific.")
    link = _link_locked(study)
    problems = _task_problems(link, kind)
    if problems:
        raise ProlificSetupError(problems)
    if len(study_url) > 500:
        raise ProlificSetupError("The participants' link is longer than 500 characters.")
    scheduled = ProlificTask.objects.filter(
        link=link, status=Computation.Status.QUEUED, scheduled_for__isnull=False
    ).first()
    if scheduled is not None and kind == ProlificTask.Kind.REVIEW:
        # The review the worker would do later is done now; its later turn then finds it done.
        ProlificTask.objects.filter(pk=scheduled.pk).update(
            scheduled_for=None, created_by=user, progress_at=timezone.now()
        )
        result = prolific_task.enqueue(scheduled.pk)
        ProlificTask.objects.filter(pk=scheduled.pk).update(task_id=result.id)
        scheduled.refresh_from_db()
        return scheduled
    row = ProlificTask.objects.create(
        link=link, kind=kind, study_url=study_url, created_by=user, progress_at=timezone.now()
    )
    result = prolific_task.enqueue(row.pk)
    ProlificTask.objects.filter(pk=row.pk).update(task_id=result.id)
    row.refresh_from_db()
    return row


@task()
def prolific_task(task_id: int) -> str:
    """Do queued Prolific work task_id in a worker; return the status it ends in."""
    return prolific_task_execute(task_id=task_id).status


def prolific_task_execute(*, task_id: int, client: ProlificClient | None = None) -> ProlificTask:
    """Do task task_id on Prolific, log what was done, and store how it ended.

    A task another worker took, or one already done, is returned as it is. A refusal from
    Prolific is stored as the task's error in plain words (and in the log).
    """
    claimed = computation_claim(ProlificTask, task_id)
    row = ProlificTask.objects.select_related("link__study").get(pk=task_id)
    if not claimed:
        return row
    link = row.link
    started = timezone.now()
    fields: dict[str, Any] = {"status": Computation.Status.FINISHED, "error": ""}
    try:
        with computation_heartbeat(ProlificTask, task_id):
            client = client or ProlificClient(token=token_decrypt(link.token_encrypted))
            progress = progress_writer(ProlificTask, task_id)
            if row.kind == ProlificTask.Kind.CREATE:
                study_create(link=link, client=client, study_url=row.study_url, user=row.created_by)
            elif row.kind == ProlificTask.Kind.PUBLISH:
                study_publish(link=link, client=client, user=row.created_by)
            else:
                submissions_review(link=link, client=client, progress=progress, user=row.created_by)
    except (ProlificError, TokenKeyMissing) as error:
        fields = {"status": Computation.Status.FAILED, "error": str(error)}
    except Exception as error:
        logger.exception("Prolific task #%s stopped with an unexpected error", task_id)
        fields = {
            "status": Computation.Status.FAILED,
            "error": f"The work on Prolific stopped with an unexpected error ({type(error).__name__}); "
            "the server's log has the details. What was done before is kept.",
        }
    if fields["status"] == Computation.Status.FINISHED and row.kind != ProlificTask.Kind.CREATE:
        _next_review_schedule(link)
    if fields["status"] == Computation.Status.FAILED:
        _log(
            link,
            ProlificAction.Kind.ERROR,
            f"{KIND_WORDS[row.kind]}: {fields['error']}",
            user=row.created_by,
        )
    now = timezone.now()
    ProlificTask.objects.filter(pk=task_id).update(
        **fields,
        finished_at=now,
        progress_at=now,
        duration_ms=int((now - started).total_seconds() * 1000),
    )
    row.refresh_from_db()
    return row


def _next_review_schedule(link: ProlificLink) -> ProlificTask | None:
    """Queue the next review PROLIFIC_REVIEW_MINUTES from now while the study still recruits.

    It recruits while its Prolific study takes participants and the cells lack completes or
    participants are still in it. Nothing is scheduled where the queue cannot wait (the
    immediate backend), or when a review is scheduled already.
    """
    minutes = project_settings.PROLIFIC_REVIEW_MINUTES
    if not minutes or not prolific_task.get_backend().supports_defer:
        return None
    link.refresh_from_db()
    if not prolific_token_set(link) or link.status not in RECRUITING:
        return None
    shortfall, _ = cells_shortfall(study=link.study)
    if not shortfall and not link.submissions.filter(status="ACTIVE").exists():
        return None
    with transaction.atomic():
        if ProlificTask.objects.filter(
            link=link, status=Computation.Status.QUEUED, scheduled_for__isnull=False
        ).exists():
            return None
        when = timezone.now() + timedelta(minutes=minutes)
        row = ProlificTask.objects.create(
            link=link, kind=ProlificTask.Kind.REVIEW, scheduled_for=when, progress_at=timezone.now()
        )
        result = prolific_task.using(run_after=when).enqueue(row.pk)
        ProlificTask.objects.filter(pk=row.pk).update(task_id=result.id)
    return row


def _prolific_id(value: Any, what: str) -> str:
    """Return Prolific's id value, refused if it does not fit the database."""
    if not isinstance(value, str) or not value or len(value) > ID_LENGTH:
        raise ProlificError(f"Prolific answered {what} the app cannot store ({value!r:.80}).")
    return value


def _study_store(link: ProlificLink, study: dict) -> None:
    """Keep what Prolific says of the study on the link."""
    status = str(study.get("status") or "")[:20]
    total = study.get("total_available_places")
    taken = study.get("places_taken")
    link.status = status
    if isinstance(total, int) and total >= 0:
        link.total_places = total
    if isinstance(taken, int) and taken >= 0:
        link.places_taken = taken
    link.synced_at = timezone.now()
    link.save(
        update_fields=["status", "total_places", "places_taken", "synced_at", "prolific_study_id"]
    )


def _study_fields(link: ProlificLink, study_url: str, places: int) -> dict:
    settings = survey_settings_for(study=link.study)
    review = [{"action": "MANUALLY_REVIEW"}]
    return {
        "name": link.name,
        "internal_name": link.internal_name,
        "description": link.description,
        "external_study_url": study_url,
        "prolific_id_option": "url_parameters",
        "completion_codes": [
            {"code": settings.prolific_code_valid, "code_type": "COMPLETED", "actions": review},
            {"code": settings.prolific_code_excluded, "code_type": "OTHER", "actions": review},
            {"code": settings.prolific_code_technical, "code_type": "OTHER", "actions": review},
        ],
        "total_available_places": places,
        "estimated_completion_time": link.estimated_minutes,
        "reward": link.reward_minor,
        "device_compatibility": ["desktop", "tablet", "mobile"],
    }


def study_create(*, link: ProlificLink, client: ProlificClient, study_url: str, user=None) -> None:
    """Create the draft study with places = cells x target; a draft made before is taken again."""
    if link.prolific_study_id:
        return
    _, cells = cells_shortfall(study=link.study)
    target = survey_settings_for(study=link.study).target_per_cell
    places = cells * target
    found = next(
        (s for s in client.studies() if s.get("internal_name") == link.internal_name), None
    )
    if found is not None:
        how = "found on Prolific (made before an answer was lost)"
    else:
        found = client.study_create(_study_fields(link, study_url, places))
        how = "created"
    link.prolific_study_id = _prolific_id(found.get("id"), "a study id")
    _study_store(link, found)
    _log(
        link,
        ProlificAction.Kind.CREATE,
        f"Draft study {link.prolific_study_id} {how}: {link.total_places} places "
        f"({cells} cells x {target}).",
        count=link.total_places,
        user=user,
    )


def study_publish(*, link: ProlificLink, client: ProlificClient, user=None) -> None:
    """Publish the draft (nothing is sent if Prolific says it is published already)."""
    study = client.study(link.prolific_study_id)
    if study.get("status") == "UNPUBLISHED":
        study = client.study_transition(link.prolific_study_id, "PUBLISH")
        _log(
            link, ProlificAction.Kind.PUBLISH, "Study published: participants can join.", user=user
        )
    _study_store(link, study)


def erased_key(value: str) -> str:
    """Return what stands for a forgotten participant's Prolific id: a keyed hash, not the id."""
    digest = hmac.new(project_settings.SECRET_KEY.encode(), value.encode(), hashlib.sha256)
    return f"erased:{digest.hexdigest()[:40]}"


@transaction.atomic
def prolific_participant_forget(*, study: Study, participant_id: str) -> int:
    """Replace a withdrawn participant's Prolific ids in the study's submissions by keyed hashes.

    The next reviews recognise the submission by its hash and leave it alone, so the ids are
    never stored again; the log says only that a submission was forgotten. Returns how many.
    """
    link = ProlificLink.objects.filter(study=study).first()
    if link is None or not participant_id:
        return 0
    rows = list(link.submissions.select_for_update().filter(participant_id=participant_id))
    for row in rows:
        row.participant_id = erased_key(row.participant_id)
        row.submission_id = erased_key(row.submission_id)
        row.study_code = ""
    ProlificSubmission.objects.bulk_update(rows, ["participant_id", "submission_id", "study_code"])
    if rows:
        _log(
            link, ProlificAction.Kind.REVIEW, "A withdrawn participant's submission was forgotten."
        )
    return len(rows)


def _submissions_store(link: ProlificLink, listed: list[dict]) -> dict[str, ProlificSubmission]:
    """Store Prolific's submissions (new rows, changed statuses); return them by submission id.

    A forgotten participant's submission (see prolific_participant_forget) is left out.
    """
    rows = {row.submission_id: row for row in link.submissions.all()}
    new, changed = [], []
    for item in listed:
        sid = _prolific_id(item.get("id"), "a submission id")
        if sid not in rows and erased_key(sid) in rows:
            continue
        status = str(item.get("status") or "")[:20]
        code = str(item.get("study_code") or "")[:40]
        row = rows.get(sid)
        if row is None:
            pid = _prolific_id(item.get("participant_id"), "a participant id")
            row = ProlificSubmission(
                link=link, submission_id=sid, participant_id=pid, status=status, study_code=code
            )
            rows[sid] = row
            new.append(row)
        elif (row.status, row.study_code) != (status, code):
            row.status, row.study_code = status, code
            changed.append(row)
    ProlificSubmission.objects.bulk_create(new, batch_size=500)
    ProlificSubmission.objects.bulk_update(changed, ["status", "study_code"], batch_size=500)
    return rows


def _decided(rows: list[ProlificSubmission], decision: str, status: str | None = None) -> None:
    now = timezone.now()
    for row in rows:
        row.decision, row.decided_at = decision, now
        if status:
            row.status = status
    ProlificSubmission.objects.bulk_update(
        rows, ["decision", "decided_at", "status"], batch_size=500
    )


def _approve(link: ProlificLink, client: ProlificClient, rows: list[ProlificSubmission]) -> int:
    """Approve rows on Prolific; after a refusal, approve those still awaiting review once."""
    ids = [row.submission_id for row in rows]
    try:
        client.submissions_bulk_approve(link.prolific_study_id, ids)
    except ProlificError as error:
        if error.status != 400:
            raise
        # Some were approved meanwhile (on Prolific, or by a call whose answer was lost).
        listed = {s.get("id"): s.get("status") for s in client.submissions(link.prolific_study_id)}
        still = [row for row in rows if listed.get(row.submission_id) == "AWAITING REVIEW"]
        if still:
            client.submissions_bulk_approve(
                link.prolific_study_id, [r.submission_id for r in still]
            )
        rows = [
            row for row in rows if listed.get(row.submission_id) in ("AWAITING REVIEW", "APPROVED")
        ]
    _decided(rows, Decision.APPROVE, "APPROVED")
    return len(rows)


def _one_by_one(
    link: ProlificLink, client: ProlificClient, rows: list[ProlificSubmission], decision: str
) -> int:
    """Reject rows, or ask them to return, one call each; a row done already counts as done."""
    done = []
    for row in rows:
        try:
            if decision == Decision.REJECT:
                client.submission_transition(
                    row.submission_id,
                    {
                        "action": "REJECT",
                        "message": REJECTION_MESSAGE,
                        "rejection_category": "FAILED_CHECK",
                    },
                )
            else:
                client.submission_request_return(row.submission_id, RETURN_REASONS)
        except ProlificError as error:
            if error.status != 400:
                raise
            now = client.submission(row.submission_id)
            if not (
                (decision == Decision.REJECT and now.get("status") == "REJECTED")
                or (decision == Decision.RETURN and now.get("return_requested"))
            ):
                raise
        done.append(row)
    _decided(done, decision, "REJECTED" if decision == Decision.REJECT else None)
    return len(done)


def _bonuses_pay(link: ProlificLink, client: ProlificClient, valid: set[str]) -> int:
    """Pay the bonus to every approved valid complete not paid yet; each batch is paid once."""
    unpaid = list(
        link.submissions.filter(
            status="APPROVED", bonus_paid_at__isnull=True, participant_id__in=valid
        )
    )
    fresh = [row for row in unpaid if not row.bonus_payment_id]
    if fresh and link.bonus_minor:
        batch = client.bonus_create(
            link.prolific_study_id, [(row.participant_id, link.bonus_minor) for row in fresh]
        )
        batch_id = _prolific_id((batch or {}).get("id"), "a bonus payment id")
        for row in fresh:
            row.bonus_payment_id, row.bonus_minor = batch_id, link.bonus_minor
        # Noted before paying: a payment whose answer is lost is paid again by its id, not anew.
        ProlificSubmission.objects.bulk_update(
            fresh, ["bonus_payment_id", "bonus_minor"], batch_size=500
        )
    paid = 0
    for batch_id in sorted({row.bonus_payment_id for row in unpaid if row.bonus_payment_id}):
        try:
            client.bonus_pay(batch_id)
        except ProlificError as error:
            if error.status != 400:  # 400: paid already
                raise
        count = link.submissions.filter(
            bonus_payment_id=batch_id, bonus_paid_at__isnull=True
        ).update(bonus_paid_at=timezone.now())
        paid += count
    return paid


def submissions_review(
    *, link: ProlificLink, client: ProlificClient, progress=None, user=None
) -> dict:
    """Read the study's submissions, act on the new ones as set, pay bonuses, top up the places.

    Valid completes are approved; excluded and technical-problem ones get the researcher's
    choice; the rest (no finished participation in the app) are left for the researcher.
    Places are added when the cells still lack completes beyond the places still open, so
    expired reservations and excluded participants are made up for. Returns the counts.
    """
    progress = progress or (lambda done, total, stage: None)
    study = link.study
    progress(0, 4, "reading the submissions")
    _study_store(link, client.study(link.prolific_study_id))
    rows = _submissions_store(link, list(client.submissions(link.prolific_study_id)))
    waiting = [row for row in rows.values() if row.status == "AWAITING REVIEW" and not row.decision]
    outcomes = prolific_outcomes(
        study=study, participant_ids=[r.participant_id for r in rows.values()]
    )
    plan: dict[str, list[ProlificSubmission]] = {d: [] for d in Decision.values}
    for row in waiting:
        outcome = outcomes.get(row.participant_id)
        decision = {
            VALID: Decision.APPROVE,
            EXCLUDED: link.excluded_action,
            TECHNICAL: link.technical_action,
        }.get(outcome, Decision.LEAVE)
        plan[decision].append(row)
    counts = {"read": len(rows)}
    progress(1, 4, "approving and marking")
    if plan[Decision.APPROVE]:
        counts["approved"] = _approve(link, client, plan[Decision.APPROVE])
        others = sum(1 for r in plan[Decision.APPROVE] if outcomes.get(r.participant_id) != VALID)
        why = f" ({others} of them excluded or with a technical problem, as set)" if others else ""
        _log(
            link,
            ProlificAction.Kind.APPROVE,
            f"{counts['approved']} submissions approved{why}.",
            count=counts["approved"],
            user=user,
        )
    for decision, kind, words in (
        (Decision.REJECT, ProlificAction.Kind.REJECT, "submissions rejected"),
        (Decision.RETURN, ProlificAction.Kind.RETURN, "participants asked to return the study"),
    ):
        if plan[decision]:
            counts[decision] = _one_by_one(link, client, plan[decision], decision)
            _log(link, kind, f"{counts[decision]} {words}.", count=counts[decision], user=user)
    progress(2, 4, "paying bonuses")
    valid = {pid for pid, outcome in outcomes.items() if outcome == VALID}
    if (
        link.bonus_minor
        or link.submissions.exclude(bonus_payment_id="").filter(bonus_paid_at__isnull=True).exists()
    ):
        paid = _bonuses_pay(link, client, valid)
        if paid:
            counts["bonuses"] = paid
            _log(
                link,
                ProlificAction.Kind.BONUS,
                f"Bonuses paid to {paid} participants ({link.bonus_minor / 100:.2f} each).",
                count=paid,
                user=user,
            )
    progress(3, 4, "filling the cells")
    counts["places_added"] = _places_top_up(link, client, user=user)
    counts["left"] = len(plan[Decision.LEAVE])
    holding = sum(1 for row in rows.values() if row.status in HOLDING)
    _log(
        link,
        ProlificAction.Kind.REVIEW,
        f"{len(rows)} submissions read ({holding} holding a place); "
        f"{counts['left']} left for you to review.",
        count=len(rows),
        user=user,
    )
    progress(4, 4, "done")
    return counts


def _places_top_up(link: ProlificLink, client: ProlificClient, *, user=None) -> int:
    """Add the places the cells still lack beyond those still open; return how many were added."""
    if link.status not in RECRUITING:
        return 0
    shortfall, _ = cells_shortfall(study=link.study)
    holding = link.submissions.filter(status__in=HOLDING).count()
    open_places = max(0, link.total_places - holding)
    missing = shortfall - open_places
    if missing <= 0:
        return 0
    study = client.study_places(link.prolific_study_id, link.total_places + missing)
    _study_store(link, study)
    _log(
        link,
        ProlificAction.Kind.PLACES,
        f"{missing} places added (now {link.total_places}): the cells lack {shortfall} valid "
        f"completes and {open_places} places were open.",
        count=missing,
        user=user,
    )
    return missing
