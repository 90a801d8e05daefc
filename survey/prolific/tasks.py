"""The work on Prolific that the worker does: queued, claimed, its outcome stored, the next review.

Each task is one of create (the draft), publish, review (survey.prolific.recruiting); a refusal
is refused at once when queued, and a failure on Prolific is stored as the task's error in
plain words and in the link's log.
"""

import logging
from datetime import timedelta
from typing import Any

from django.conf import settings
from django.contrib.auth.models import AbstractBaseUser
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
from survey.prolific.models import ProlificAction, ProlificLink, ProlificTask
from survey.prolific.recruiting import study_create, study_publish, submissions_review
from survey.prolific.secrets import TokenKeyMissing, token_decrypt
from survey.prolific.selectors import RECRUITING, cells_shortfall, prolific_token_set
from survey.prolific.setup import ProlificSetupError, action_log, link_locked
from survey.selectors.settings import prolific_codes_missing, survey_settings_for

KIND_WORDS = {
    ProlificTask.Kind.CREATE: "Creating the draft",
    ProlificTask.Kind.PUBLISH: "Publishing",
    ProlificTask.Kind.REVIEW: "Reviewing",
}

logger = logging.getLogger(__name__)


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
    codes = survey_settings_for(study=link.study)
    if kind == ProlificTask.Kind.CREATE:
        problems = []
        if link.prolific_study_id:
            problems.append("This study already has its Prolific study.")
        if not codes.prolific_completion_url:
            problems.append("The Prolific entry is off: set the Prolific completion URL.")
        if prolific_codes_missing(settings=codes) or not (
            codes.prolific_code_excluded and codes.prolific_code_technical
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
    link = link_locked(study)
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
        action_log(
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
    minutes = settings.PROLIFIC_REVIEW_MINUTES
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
