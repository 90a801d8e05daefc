"""Mentions, assignments, submissions, adjudicated gold and the undo log of annotation."""

from django.conf import settings
from django.db import models
from django.db.models import F, Q
from django.db.models.functions import Length
from django.db.models.lookups import LessThanOrEqual

from modeling.engine.statuses import LINGUISTIC_STATUSES
from studies.models import Monologue, SceneObject, Study, Utterance


class AnnotationSettings(models.Model):
    class AssignmentMode(models.TextChoices):
        EVERYONE = "everyone", "Every annotator gets every monologue"
        EXPLICIT = "explicit", "Only the monologues assigned to each annotator"

    study = models.OneToOneField(
        Study, on_delete=models.CASCADE, related_name="annotation_settings"
    )
    max_topics = models.PositiveSmallIntegerField(
        default=2,
        help_text="Most topic mentions an utterance may have; two topics count as equally probable.",
    )
    assignment_mode = models.CharField(
        max_length=10, choices=AssignmentMode.choices, default=AssignmentMode.EVERYONE
    )
    suggestions = models.BooleanField(
        default=True,
        help_text="Offer each annotator likely mentions learned from their own links and the "
        "objects' labels and aliases; off for unprimed annotators.",
    )

    class Meta:
        verbose_name_plural = "annotation settings"
        constraints = [
            models.CheckConstraint(condition=Q(max_topics__gte=1), name="max_topics_at_least_1"),
            models.CheckConstraint(
                condition=Q(assignment_mode__in=["everyone", "explicit"]),
                name="assignment_mode_known",
            ),
        ]

    def __str__(self) -> str:
        return f"Annotation settings of {self.study}"


class Assignment(models.Model):
    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="annotation_assignments"
    )
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="assignments")
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [
            models.UniqueConstraint(
                fields=["annotator", "monologue"], name="one_assignment_per_annotator_monologue"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} → {self.annotator}"


class Mention(models.Model):
    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="mentions"
    )
    utterance = models.ForeignKey(Utterance, on_delete=models.CASCADE, related_name="mentions")
    start = models.PositiveIntegerField(help_text="Offset of the first character.")
    end = models.PositiveIntegerField(help_text="Offset after the last character.")
    text = models.TextField(help_text="The utterance text between start and end.")
    is_topic = models.BooleanField(default=False)
    # The annotator's own remarks for the researcher who adjudicates; never shown to others.
    note = models.CharField(max_length=500, blank=True)
    is_unsure = models.BooleanField(default=False, help_text="The annotator was not sure.")
    suggested = models.BooleanField(
        default=False, help_text="Created by accepting a suggestion, not by selecting words."
    )
    objects_linked = models.ManyToManyField(SceneObject, related_name="mentions")
    created_at = models.DateTimeField(auto_now_add=True)
    updated_at = models.DateTimeField(auto_now=True)

    class Meta:
        ordering = ["utterance", "start", "end", "id"]
        indexes = [models.Index(fields=["annotator", "utterance"], name="mention_annotator_utt")]
        constraints = [
            models.CheckConstraint(condition=Q(start__gte=0), name="mention_start_not_negative"),
            models.CheckConstraint(
                condition=Q(start__lt=F("end")), name="mention_start_before_end"
            ),
            # SQLite does not hold a CharField to its max_length; this holds it everywhere.
            models.CheckConstraint(
                condition=LessThanOrEqual(Length("note"), 500), name="mention_note_max_length"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.text!r} ({self.utterance})"


class SuggestionRejection(models.Model):
    """A span an annotator turned down as a suggestion; it is never suggested to them again."""

    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="suggestion_rejections"
    )
    utterance = models.ForeignKey(
        Utterance, on_delete=models.CASCADE, related_name="suggestion_rejections"
    )
    start = models.PositiveIntegerField()
    end = models.PositiveIntegerField()
    text = models.TextField()
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [
            models.UniqueConstraint(
                fields=["annotator", "utterance", "start", "end"],
                name="one_rejection_per_annotator_span",
            ),
            models.CheckConstraint(
                condition=Q(start__lt=F("end")), name="rejection_start_before_end"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.text!r} rejected by {self.annotator} ({self.utterance})"


class Submission(models.Model):
    class State(models.TextChoices):
        IN_PROGRESS = "in_progress", "In progress"
        SUBMITTED = "submitted", "Submitted"

    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="annotation_submissions"
    )
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="submissions")
    state = models.CharField(max_length=12, choices=State.choices, default=State.IN_PROGRESS)
    started_at = models.DateTimeField(auto_now_add=True)
    submitted_at = models.DateTimeField(null=True, blank=True)
    reopened_at = models.DateTimeField(null=True, blank=True)
    reopened_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )

    class Meta:
        constraints = [
            models.UniqueConstraint(
                fields=["annotator", "monologue"], name="one_submission_per_annotator_monologue"
            ),
            models.CheckConstraint(
                condition=Q(state__in=["in_progress", "submitted"]), name="submission_state_known"
            ),
            models.CheckConstraint(
                condition=~Q(state="submitted") | Q(submitted_at__isnull=False),
                name="submitted_has_time",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} by {self.annotator}: {self.state}"


class Adjudication(models.Model):
    """One decision of a researcher on an item; the newest per item is the gold status."""

    utterance = models.ForeignKey(Utterance, on_delete=models.CASCADE, related_name="adjudications")
    scene_object = models.ForeignKey(
        SceneObject, on_delete=models.CASCADE, related_name="adjudications"
    )
    # An empty status withdraws the gold, so the annotators' mean applies again.
    status = models.CharField(max_length=1, blank=True)
    is_current = models.BooleanField(default=True)
    decided_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    decided_at = models.DateTimeField(auto_now_add=True)
    note = models.CharField(max_length=200, blank=True)

    class Meta:
        ordering = ["-decided_at", "-id"]
        constraints = [
            models.CheckConstraint(
                condition=Q(status__in=["", *LINGUISTIC_STATUSES]), name="adjudication_status_known"
            ),
            models.UniqueConstraint(
                fields=["utterance", "scene_object"],
                condition=Q(is_current=True),
                name="one_current_adjudication_per_item",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.utterance} {self.scene_object.slug}: {self.status or '(cleared)'}"


class MentionAction(models.Model):
    """One change an annotator made to a monologue, kept so undo and redo survive reloads."""

    class Kind(models.TextChoices):
        CREATE = "create", "Create"
        UPDATE = "update", "Update"
        DELETE = "delete", "Delete"

    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="mention_actions"
    )
    monologue = models.ForeignKey(
        Monologue, on_delete=models.CASCADE, related_name="mention_actions"
    )
    seq = models.PositiveIntegerField()
    kind = models.CharField(max_length=6, choices=Kind.choices)
    # Snapshots of the mention ({id, utterance, start, end, text, is_topic, note, is_unsure,
    # objects}); older ones lack note and is_unsure.
    before = models.JSONField(null=True, blank=True)
    after = models.JSONField(null=True, blank=True)
    undone = models.BooleanField(default=False)
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["annotator", "monologue", "seq"]
        constraints = [
            models.UniqueConstraint(
                fields=["annotator", "monologue", "seq"], name="mention_action_seq_unique"
            ),
            models.CheckConstraint(
                condition=Q(kind__in=["create", "update", "delete"]), name="mention_action_kind"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.kind} #{self.seq} in {self.monologue.slug} by {self.annotator}"
