"""Mentions, cues, assignments, submissions, adjudicated gold and the undo log of annotation."""

from django.conf import settings
from django.db import models
from django.db.models import F, Q
from django.db.models.functions import Length
from django.db.models.lookups import LessThanOrEqual

from modeling.engine.cues import CUE_STATUSES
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

    class Layers(models.TextChoices):
        MENTIONS = "mentions", "Mentions"
        CUES = "cues", "Cues (gaze and gesture on the recording)"
        BOTH = "both", "Mentions and cues"

    class CueAnnotators(models.TextChoices):
        ASSIGNED = "assigned", "Every annotator of the monologue"
        CHOSEN = "chosen", "Only the chosen annotators"

    layers = models.CharField(max_length=8, choices=Layers.choices, default=Layers.MENTIONS)
    cue_annotators_mode = models.CharField(
        max_length=8, choices=CueAnnotators.choices, default=CueAnnotators.ASSIGNED
    )
    # Read only when cue_annotators_mode is "chosen"; each still needs the monologue assigned.
    cue_annotators = models.ManyToManyField(
        settings.AUTH_USER_MODEL, blank=True, related_name="cue_annotation_settings"
    )

    class Meta:
        verbose_name_plural = "annotation settings"
        constraints = [
            models.CheckConstraint(condition=Q(max_topics__gte=1), name="max_topics_at_least_1"),
            models.CheckConstraint(
                condition=Q(assignment_mode__in=["everyone", "explicit"]),
                name="assignment_mode_known",
            ),
            models.CheckConstraint(
                condition=Q(layers__in=["mentions", "cues", "both"]), name="annotation_layers_known"
            ),
            models.CheckConstraint(
                condition=Q(cue_annotators_mode__in=["assigned", "chosen"]),
                name="cue_annotators_mode_known",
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


class CueKind(models.Model):
    """A kind of cue a study's annotators mark ("holds up"), and which engine kind it counts as."""

    class CountsAs(models.TextChoices):
        GAZE = "gaze", "Gaze"
        GESTURE = "gesture", "Gesture"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="cue_kinds")
    name = models.CharField(max_length=40)
    counts_as = models.CharField(max_length=7, choices=CountsAs.choices)
    position = models.PositiveSmallIntegerField(default=0)

    class Meta:
        ordering = ["study", "position", "id"]
        constraints = [
            models.UniqueConstraint(fields=["study", "name"], name="cue_kind_name_unique_in_study"),
            models.CheckConstraint(
                condition=Q(counts_as__in=["gaze", "gesture"]), name="cue_kind_counts_as_known"
            ),
            models.CheckConstraint(condition=~Q(name=""), name="cue_kind_name_not_empty"),
            models.CheckConstraint(
                condition=LessThanOrEqual(Length("name"), 40), name="cue_kind_name_max_length"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.name} ({self.counts_as})"


class CueSource(models.Model):
    """One cue annotator of a monologue: an annotator's own marks or an imported tier set."""

    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="cue_sources")
    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL,
        null=True,
        blank=True,
        on_delete=models.CASCADE,
        related_name="cue_sources",
    )
    imported_name = models.CharField(
        max_length=255, blank=True, help_text="The imported file's name (an ELAN or TextGrid file)."
    )
    imported_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    imported_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["monologue", "id"]
        constraints = [
            models.CheckConstraint(
                condition=(Q(annotator__isnull=False) & Q(imported_name=""))
                | (Q(annotator__isnull=True) & ~Q(imported_name="")),
                name="cue_source_annotator_or_import",
            ),
            models.UniqueConstraint(
                fields=["monologue", "annotator"],
                condition=Q(annotator__isnull=False),
                name="one_cue_source_per_annotator_monologue",
            ),
        ]

    def __str__(self) -> str:
        return f"Cues of {self.monologue.slug} by {self.key}"

    @property
    def key(self) -> str:
        """Return the name the source goes by in exports and the engine's intervals."""
        if self.annotator_id is not None:
            return self.annotator.get_username()
        return f"import:{self.imported_name}"


class Cue(models.Model):
    """An interval [start, end) of the monologue's recording in which the speaker cues an object."""

    source = models.ForeignKey(CueSource, on_delete=models.CASCADE, related_name="cues")
    kind = models.ForeignKey(CueKind, on_delete=models.PROTECT, related_name="cues")
    scene_object = models.ForeignKey(SceneObject, on_delete=models.CASCADE, related_name="cues")
    start_seconds = models.FloatField()
    end_seconds = models.FloatField()
    created_at = models.DateTimeField(auto_now_add=True)
    updated_at = models.DateTimeField(auto_now=True)

    class Meta:
        ordering = ["source", "start_seconds", "end_seconds", "id"]
        constraints = [
            models.CheckConstraint(
                condition=Q(start_seconds__gte=0), name="cue_start_not_negative"
            ),
            models.CheckConstraint(
                condition=Q(start_seconds__lt=F("end_seconds")), name="cue_start_before_end"
            ),
        ]

    def __str__(self) -> str:
        return (
            f"{self.kind.name} at {self.scene_object.slug} {self.start_seconds}-{self.end_seconds}"
        )


class MentionAction(models.Model):
    """One change an annotator made to a monologue, kept so undo and redo survive reloads."""

    class Kind(models.TextChoices):
        CREATE = "create", "Create"
        UPDATE = "update", "Update"
        DELETE = "delete", "Delete"

    class Layer(models.TextChoices):
        MENTION = "mention", "Mention"
        CUE = "cue", "Cue"

    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="mention_actions"
    )
    monologue = models.ForeignKey(
        Monologue, on_delete=models.CASCADE, related_name="mention_actions"
    )
    seq = models.PositiveIntegerField()
    kind = models.CharField(max_length=6, choices=Kind.choices)
    # Mentions and cues share one history, so that undo takes back the latest change of either.
    layer = models.CharField(max_length=7, choices=Layer.choices, default=Layer.MENTION)
    # Snapshots of the mention ({id, utterance, start, end, text, is_topic, note, is_unsure,
    # objects}; older ones lack note and is_unsure) or of the cue ({id, kind, object, start,
    # end}).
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
            models.CheckConstraint(
                condition=Q(layer__in=["mention", "cue"]), name="mention_action_layer_known"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.kind} #{self.seq} in {self.monologue.slug} by {self.annotator}"


class CueImportDraft(models.Model):
    """An uploaded file of cue tiers, kept between its upload and its confirmed mapping."""

    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="+")
    uploaded_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="+"
    )
    file_name = models.CharField(max_length=255)
    # In the database, not in media storage: the file is never served, and goes with the draft.
    content = models.BinaryField()
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [
            models.CheckConstraint(condition=~Q(file_name=""), name="cue_import_draft_named"),
        ]

    def __str__(self) -> str:
        return f"{self.file_name} for {self.monologue.slug}, not yet mapped"


class CueAdjudication(models.Model):
    """A researcher's decision of the cue status of a step x object; the newest one holds."""

    monologue = models.ForeignKey(
        Monologue, on_delete=models.CASCADE, related_name="cue_adjudications"
    )
    step = models.PositiveIntegerField(help_text="The step's number in its monologue, from 1.")
    scene_object = models.ForeignKey(
        SceneObject, on_delete=models.CASCADE, related_name="cue_adjudications"
    )
    # An empty status withdraws the decision, so that the cue annotators' mean applies again.
    status = models.CharField(max_length=7, blank=True)
    is_current = models.BooleanField(default=True)
    decided_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    decided_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["-decided_at", "-id"]
        constraints = [
            models.CheckConstraint(
                condition=Q(status__in=["", *CUE_STATUSES]), name="cue_adjudication_status_known"
            ),
            models.CheckConstraint(condition=Q(step__gte=1), name="cue_adjudication_step_from_1"),
            models.UniqueConstraint(
                fields=["monologue", "step", "scene_object"],
                condition=Q(is_current=True),
                name="one_current_cue_adjudication_per_item",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} step {self.step} {self.scene_object.slug}: {self.status}"
