"""A study's link to Prolific: the token, the researcher's choices, the submissions, the log."""

from django.conf import settings
from django.db import models
from django.db.models import Q
from django.utils import timezone

from studies.models import Computation, Study

# Prolific's ids are 24 hex digits; answers with longer ones are refused before writing.
ID_LENGTH = 64


class Decision(models.TextChoices):
    APPROVE = "approve", "Approve (paid)"
    REJECT = "reject", "Reject"
    RETURN = "return", "Ask the participant to return it"
    LEAVE = "leave", "Leave it for me to review on Prolific"


class ProlificLink(models.Model):
    """The study's Prolific study, the token that reaches it and how its submissions are reviewed."""

    study = models.OneToOneField(Study, on_delete=models.CASCADE, related_name="prolific_link")
    token_encrypted = models.TextField(
        blank=True, help_text="The researcher's API token, encrypted with PROLIFIC_TOKEN_KEY."
    )
    token_set_at = models.DateTimeField(null=True, blank=True)
    name = models.CharField(max_length=120, blank=True, help_text="The title participants see.")
    description = models.TextField(blank=True, help_text="What participants read before joining.")
    reward_minor = models.PositiveIntegerField(
        default=0, help_text="Pay per submission in pence or cents (the account's currency)."
    )
    bonus_minor = models.PositiveIntegerField(
        default=0, help_text="Bonus per valid complete in pence or cents; 0: no bonus."
    )
    estimated_minutes = models.PositiveIntegerField(default=10)
    excluded_action = models.CharField(
        max_length=10, choices=Decision.choices, default=Decision.APPROVE
    )
    technical_action = models.CharField(
        max_length=10, choices=Decision.choices, default=Decision.RETURN
    )
    prolific_study_id = models.CharField(max_length=ID_LENGTH, blank=True)
    status = models.CharField(max_length=20, blank=True, help_text="Prolific's, as last read.")
    total_places = models.PositiveIntegerField(default=0)
    places_taken = models.PositiveIntegerField(default=0)
    submission_counts = models.JSONField(
        default=dict, blank=True, help_text="Submissions per Prolific status, as last read."
    )
    synced_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        constraints = [
            models.CheckConstraint(
                condition=Q(estimated_minutes__gte=1), name="prolific_minutes_at_least_1"
            ),
            models.CheckConstraint(
                condition=Q(excluded_action__in=Decision.values)
                & Q(technical_action__in=Decision.values),
                name="prolific_actions_known",
            ),
            models.UniqueConstraint(
                fields=["prolific_study_id"],
                condition=~Q(prolific_study_id=""),
                name="prolific_study_linked_once",
            ),
        ]

    def __str__(self) -> str:
        return f"Prolific link of {self.study}"

    @property
    def internal_name(self) -> str:
        """Return the name that finds this link's draft on Prolific again after a lost answer."""
        return f"givenness:{self.study.slug}:{self.pk}"


class ProlificSubmission(models.Model):
    """A submission on the linked Prolific study and what the app did with it."""

    link = models.ForeignKey(ProlificLink, on_delete=models.CASCADE, related_name="submissions")
    submission_id = models.CharField(max_length=ID_LENGTH)
    participant_id = models.CharField(max_length=ID_LENGTH)
    status = models.CharField(max_length=20, help_text="Prolific's, as last read.")
    study_code = models.CharField(max_length=40, blank=True)
    decision = models.CharField(max_length=10, choices=Decision.choices, blank=True)
    decided_at = models.DateTimeField(null=True, blank=True)
    bonus_minor = models.PositiveIntegerField(default=0)
    bonus_payment_id = models.CharField(max_length=ID_LENGTH, blank=True)
    bonus_paid_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["link", "pk"]
        constraints = [
            models.UniqueConstraint(
                fields=["link", "submission_id"], name="prolific_submission_once"
            ),
            # Prolific takes a participant once per study: never two submissions to approve.
            models.UniqueConstraint(
                fields=["link", "participant_id"], name="prolific_participant_once"
            ),
            models.CheckConstraint(
                condition=Q(decision="", decided_at__isnull=True)
                | (~Q(decision="") & Q(decided_at__isnull=False)),
                name="prolific_decision_has_time",
            ),
            models.CheckConstraint(
                condition=Q(bonus_paid_at__isnull=True) | ~Q(bonus_payment_id=""),
                name="prolific_bonus_paid_has_payment",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.participant_id} ({self.status})"


class ProlificAction(models.Model):
    """One thing the app did on Prolific (or failed to do), for the dashboard's log."""

    class Kind(models.TextChoices):
        TOKEN = "token", "Token"
        SETUP = "setup", "Recruitment settings"
        CREATE = "create", "Draft created"
        PUBLISH = "publish", "Published"
        APPROVE = "approve", "Approved"
        REJECT = "reject", "Rejected"
        RETURN = "return", "Return requested"
        BONUS = "bonus", "Bonuses paid"
        PLACES = "places", "Places added"
        REVIEW = "review", "Submissions read"
        ERROR = "error", "Failed"

    link = models.ForeignKey(ProlificLink, on_delete=models.CASCADE, related_name="actions")
    at = models.DateTimeField(default=timezone.now)
    kind = models.CharField(max_length=10, choices=Kind.choices)
    count = models.PositiveIntegerField(default=0)
    detail = models.CharField(max_length=500, blank=True)
    user = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )

    class Meta:
        ordering = ["-at", "-pk"]
        constraints = [
            models.CheckConstraint(
                condition=Q(
                    kind__in=[
                        "token",
                        "setup",
                        "create",
                        "publish",
                        "approve",
                        "reject",
                        "return",
                        "bonus",
                        "places",
                        "review",
                        "error",
                    ]
                ),
                name="prolific_action_kind_known",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.get_kind_display()} {self.at:%Y-%m-%d %H:%M}"


class ProlificTask(Computation):
    """A call to Prolific that a worker makes: create the draft, publish it, review submissions."""

    class Kind(models.TextChoices):
        CREATE = "create", "Create the draft study"
        PUBLISH = "publish", "Publish the study"
        REVIEW = "review", "Review submissions and fill the cells"

    link = models.ForeignKey(ProlificLink, on_delete=models.CASCADE, related_name="tasks")
    kind = models.CharField(max_length=10, choices=Kind.choices)
    status = models.CharField(
        max_length=10, choices=Computation.Status.choices, default=Computation.Status.QUEUED
    )
    study_url = models.CharField(
        max_length=500, blank=True, help_text="The participants' link Prolific opens (a draft's)."
    )
    task_id = models.CharField(max_length=64, blank=True)
    scheduled_for = models.DateTimeField(
        null=True, blank=True, help_text="A review the worker does on its own, not before then."
    )
    error = models.TextField(blank=True)
    finished_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["-created_at", "-id"]
        constraints = [
            models.CheckConstraint(
                condition=Q(kind__in=["create", "publish", "review"]),
                name="prolific_task_kind_known",
            ),
            models.CheckConstraint(
                condition=Q(status__in=["queued", "running", "finished", "failed"]),
                name="prolific_task_status_known",
            ),
            *Computation.status_constraints(
                finished=Q(status="finished"),
                outcome_name="prolific_task_failed_has_error",
                progress_name="prolific_task_progress_within_total",
            ),
            Computation.heartbeat_constraint("prolific_task_heartbeat_has_worker"),
        ]

    def __str__(self) -> str:
        return f"{self.get_kind_display()} ({self.get_status_display()})"
