"""The study material every app shares: study, scene, objects, monologues, utterances."""

from django.conf import settings
from django.db import models
from django.db.models import Q
from django.urls import reverse

from studies.validators import validate_colour, validate_polygon


class Study(models.Model):
    DRAFT = "draft"
    LIVE = "live"
    CLOSED = "closed"
    STATUSES = [(DRAFT, "Draft"), (LIVE, "Live"), (CLOSED, "Closed")]

    slug = models.SlugField(unique=True)
    title = models.CharField(max_length=200)
    description = models.TextField(blank=True)
    consent_text = models.TextField(
        blank=True, help_text="Shown to participants before they take part (plain text)."
    )
    guidelines = models.TextField(
        blank=True, help_text="Annotation guidelines for annotators (Markdown or plain text)."
    )
    # Participants may enter a live study only; a draft is being built, a closed one is over.
    status = models.CharField(max_length=10, choices=STATUSES, default=DRAFT)
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["slug"]
        verbose_name_plural = "studies"
        constraints = [
            models.CheckConstraint(
                condition=Q(status__in=["draft", "live", "closed"]), name="study_status_known"
            ),
        ]

    def __str__(self) -> str:
        return self.title


def scene_upload_to(instance: "Scene", filename: str) -> str:
    return f"studies/{instance.study.slug}/{filename}"


class Scene(models.Model):
    study = models.OneToOneField(Study, on_delete=models.CASCADE, related_name="scene")
    image = models.FileField(upload_to=scene_upload_to, help_text="SVG or PNG.")
    width = models.PositiveIntegerField(help_text="Intrinsic width of the image in pixels.")
    height = models.PositiveIntegerField(help_text="Intrinsic height of the image in pixels.")

    class Meta:
        constraints = [
            models.CheckConstraint(
                condition=Q(width__gt=0) & Q(height__gt=0), name="scene_size_positive"
            ),
        ]

    def __str__(self) -> str:
        return f"Scene of {self.study}"


class SceneObject(models.Model):
    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="scene_objects")
    slug = models.SlugField()
    label = models.CharField(max_length=100)
    colour = models.CharField(max_length=7, validators=[validate_colour], default="#1f77b4")
    order = models.PositiveIntegerField()
    aliases = models.CharField(
        max_length=300,
        blank=True,
        help_text="Other names annotators may use, comma-separated: “the tube, the pipe”.",
    )
    polygon = models.JSONField(
        validators=[validate_polygon],
        help_text="Hotspot: [[x, y], ...] with at least 3 points, normalised to 0..1.",
    )

    class Meta:
        ordering = ["study", "order"]
        constraints = [
            models.UniqueConstraint(fields=["study", "slug"], name="object_slug_unique_in_study"),
            models.UniqueConstraint(fields=["study", "order"], name="object_order_unique_in_study"),
        ]

    def __str__(self) -> str:
        return self.label


class Monologue(models.Model):
    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="monologues")
    slug = models.SlugField()
    title = models.CharField(max_length=200)
    description = models.TextField(blank=True)
    order = models.PositiveIntegerField()

    class Meta:
        ordering = ["study", "order"]
        constraints = [
            models.UniqueConstraint(
                fields=["study", "slug"], name="monologue_slug_unique_in_study"
            ),
            models.UniqueConstraint(
                fields=["study", "order"], name="monologue_order_unique_in_study"
            ),
        ]

    def __str__(self) -> str:
        return self.title


def audio_upload_to(instance: "Utterance", filename: str) -> str:
    return f"studies/{instance.monologue.study.slug}/audio/{filename}"


class Utterance(models.Model):
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="utterances")
    order = models.PositiveIntegerField(help_text="1-based position in the monologue.")
    text = models.TextField()
    audio = models.FileField(upload_to=audio_upload_to, blank=True)
    # Safari and iOS do not play Ogg (nor every WebM recording): with ffmpeg installed, such
    # audio also gets an AAC rendition in M4A, which the participant's browser falls back to.
    audio_universal = models.FileField(
        upload_to=audio_upload_to,
        blank=True,
        help_text="AAC (M4A) rendition of Ogg or WebM audio, for browsers that cannot play it.",
    )

    # Where the utterance is spoken in its monologue's recording: its first word's start and its
    # last word's end, kept equal to them by the services that write words.
    start_seconds = models.FloatField(null=True, blank=True)
    end_seconds = models.FloatField(null=True, blank=True)

    class Meta:
        ordering = ["monologue", "order"]
        constraints = [
            models.UniqueConstraint(
                fields=["monologue", "order"], name="utterance_order_unique_in_monologue"
            ),
            models.CheckConstraint(condition=Q(order__gte=1), name="utterance_order_from_1"),
            models.CheckConstraint(condition=~Q(text=""), name="utterance_text_not_empty"),
            models.CheckConstraint(
                condition=Q(start_seconds__isnull=True, end_seconds__isnull=True)
                | Q(
                    start_seconds__isnull=False,
                    end_seconds__isnull=False,
                    start_seconds__gte=0,
                    end_seconds__gte=models.F("start_seconds"),
                ),
                name="utterance_times_ordered",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} U{self.order}"


class ProbePoint(models.Model):
    """A place inside an utterance where a prefix may end: the end of the word before offset.

    The end of every utterance is a probe point without a row; a monologue without rows has
    one step per utterance, the paper's design.
    """

    utterance = models.ForeignKey(Utterance, on_delete=models.CASCADE, related_name="probe_points")
    offset = models.PositiveIntegerField(
        help_text="Character offset in the utterance's text where the step ends (a word's end)."
    )

    class Meta:
        ordering = ["utterance", "offset"]
        constraints = [
            models.UniqueConstraint(
                fields=["utterance", "offset"], name="probe_point_once_per_offset"
            ),
            models.CheckConstraint(condition=Q(offset__gte=1), name="probe_point_after_a_word"),
        ]

    def __str__(self) -> str:
        return f"{self.utterance} at {self.offset}"

    @property
    def monologue(self) -> Monologue:
        return self.utterance.monologue


class Word(models.Model):
    """One word of an utterance's text and, once aligned, when the recording speaks it."""

    utterance = models.ForeignKey(Utterance, on_delete=models.CASCADE, related_name="words")
    index = models.PositiveIntegerField(help_text="1-based position in the utterance.")
    text = models.CharField(max_length=100)
    char_start = models.PositiveIntegerField(help_text="Where the word starts in the text.")
    char_end = models.PositiveIntegerField(help_text="Where the word ends in the text (after it).")
    # Seconds into the monologue's recording; empty when alignment did not find the word.
    start_seconds = models.FloatField(null=True, blank=True)
    end_seconds = models.FloatField(null=True, blank=True)
    # Set by hand on the waveform view: re-alignment keeps such a boundary.
    start_corrected = models.BooleanField(default=False)
    end_corrected = models.BooleanField(default=False)

    class Meta:
        ordering = ["utterance", "index"]
        constraints = [
            models.UniqueConstraint(fields=["utterance", "index"], name="word_index_unique"),
            models.CheckConstraint(condition=Q(index__gte=1), name="word_index_from_1"),
            models.CheckConstraint(condition=~Q(text=""), name="word_text_not_empty"),
            models.CheckConstraint(
                condition=Q(char_end__gt=models.F("char_start")), name="word_chars_ordered"
            ),
            models.CheckConstraint(
                condition=Q(start_seconds__isnull=True, end_seconds__isnull=True)
                | Q(
                    start_seconds__isnull=False,
                    end_seconds__isnull=False,
                    start_seconds__gte=0,
                    end_seconds__gte=models.F("start_seconds"),
                ),
                name="word_times_ordered",
            ),
            models.CheckConstraint(
                condition=Q(start_corrected=False) | Q(start_seconds__isnull=False),
                name="word_corrected_start_has_time",
            ),
            models.CheckConstraint(
                condition=Q(end_corrected=False) | Q(end_seconds__isnull=False),
                name="word_corrected_end_has_time",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.utterance} w{self.index} {self.text}"


def distractor_upload_to(instance: "DistractorScene", filename: str) -> str:
    return f"studies/{instance.study.slug}/distractors/{filename}"


class DistractorScene(models.Model):
    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="distractors")
    label = models.CharField(max_length=100)
    image = models.FileField(upload_to=distractor_upload_to)
    order = models.PositiveIntegerField()

    class Meta:
        ordering = ["study", "order"]
        constraints = [
            models.UniqueConstraint(
                fields=["study", "order"], name="distractor_order_unique_in_study"
            ),
        ]

    def __str__(self) -> str:
        return self.label


class StudyChange(models.Model):
    """One harmless edit of a study's material, shown on its page as a recent change."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="changes")
    user = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.SET_NULL, null=True, blank=True
    )
    what = models.CharField(max_length=500)
    at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["-at", "-id"]
        indexes = [models.Index(fields=["study", "-at"], name="study_change_recent")]

    def __str__(self) -> str:
        return f"{self.study.slug}: {self.what}"


class Computation(models.Model):
    """What a worker computes and reports progress on: a model run, a study plan, an import."""

    class Status(models.TextChoices):
        QUEUED = "queued", "Queued"
        RUNNING = "running", "Running"
        FINISHED = "finished", "Finished"
        FAILED = "failed", "Failed"

    status = models.CharField(max_length=10, choices=Status.choices)
    progress_stage = models.CharField(max_length=40, blank=True)
    progress_done = models.PositiveIntegerField(default=0)
    progress_total = models.PositiveIntegerField(default=0)
    progress_at = models.DateTimeField(null=True, blank=True)
    # The process computing it (host:pid) and when it last said it still was; kept once it ends.
    worker = models.CharField(max_length=100, blank=True)
    heartbeat_at = models.DateTimeField(null=True, blank=True)
    duration_ms = models.PositiveIntegerField(default=0)
    created_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        abstract = True
        ordering = ["study", "-created_at", "-id"]

    @staticmethod
    def status_constraints(
        *, finished: Q, outcome_name: str, progress_name: str
    ) -> list[models.CheckConstraint]:
        """Return the checks: a finished row satisfies finished, a failed one has an error."""
        return [
            models.CheckConstraint(
                condition=finished
                | (Q(status="failed") & ~Q(error=""))
                | Q(status__in=["queued", "running"]),
                name=outcome_name,
            ),
            # Progress is within its total, the bar never past its end.
            models.CheckConstraint(
                condition=Q(progress_done__lte=models.F("progress_total")), name=progress_name
            ),
        ]

    @staticmethod
    def heartbeat_constraint(name: str) -> models.CheckConstraint:
        """Return the check: a heartbeat comes with its worker, and a queued row has neither."""
        return models.CheckConstraint(
            condition=Q(worker="", heartbeat_at__isnull=True)
            | (~Q(worker="") & Q(heartbeat_at__isnull=False) & ~Q(status="queued")),
            name=name,
        )

    @property
    def is_finished(self) -> bool:
        return self.status == self.Status.FINISHED

    @property
    def is_pending(self) -> bool:
        """Return whether it is still queued or running."""
        return self.status in (self.Status.QUEUED, self.Status.RUNNING)


class ImportJob(Computation):
    """An import from the page (a bundle, or an engine data set) and what became of it."""

    class Kind(models.TextChoices):
        BUNDLE = "bundle", "Study bundle"
        ENGINE_DATA = "engine_data", "linguistic.csv and responses.csv"

    kind = models.CharField(max_length=12, choices=Kind.choices)
    status = models.CharField(
        max_length=10, choices=Computation.Status.choices, default=Computation.Status.QUEUED
    )
    slug = models.CharField(
        max_length=50,
        blank=True,
        help_text="The study imported into, or the new study's slug (a bundle's own when empty).",
    )
    create = models.BooleanField(
        default=False, help_text="Whether the import makes a new study (an engine data set)."
    )
    uploads = models.JSONField(
        default=dict,
        blank=True,
        help_text="The uploaded files' names in the media storage, by role; emptied at the end.",
    )
    task_id = models.CharField(
        max_length=64, blank=True, help_text="The background task that imports the upload."
    )
    problems = models.JSONField(
        default=list, blank=True, help_text="Why a failed import was refused, one line each."
    )
    study = models.ForeignKey(
        Study,
        on_delete=models.CASCADE,
        null=True,
        blank=True,
        related_name="import_jobs",
        help_text="The study the import wrote, once it is finished.",
    )
    result_url = models.CharField(max_length=200, blank=True)
    finished_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["-created_at", "-id"]
        constraints = [
            models.CheckConstraint(
                condition=Q(kind__in=["bundle", "engine_data"]), name="import_job_kind_known"
            ),
            models.CheckConstraint(
                condition=Q(status__in=["queued", "running", "finished", "failed"]),
                name="import_job_status_known",
            ),
            models.CheckConstraint(
                condition=Q(progress_done__lte=models.F("progress_total")),
                name="import_job_progress_within_total",
            ),
            models.CheckConstraint(
                condition=~Q(status="finished") | Q(study__isnull=False),
                name="import_job_finished_has_study",
            ),
            Computation.heartbeat_constraint("import_job_heartbeat_has_worker"),
        ]

    def __str__(self) -> str:
        return f"Import #{self.pk} ({self.get_kind_display()}, {self.status})"

    def get_absolute_url(self) -> str:
        return reverse("import-job", args=[self.pk])

    @property
    def is_pending(self) -> bool:
        """Return whether the import is still queued or running."""
        return self.status in (self.Status.QUEUED, self.Status.RUNNING)


def recording_upload_to(instance: "Recording", filename: str) -> str:
    return f"studies/{instance.monologue.study.slug}/recordings/{filename}"


class Recording(Computation):
    """A monologue's recording in one take, and its alignment to the transcript (a computation)."""

    AUDIO = "audio"
    VIDEO = "video"
    KINDS = [(AUDIO, "Audio"), (VIDEO, "Video")]

    class Source(models.TextChoices):
        ALIGNER = "aligner", "Forced alignment"
        TEXTGRID = "textgrid", "Praat TextGrid"
        EAF = "eaf", "ELAN"

    monologue = models.OneToOneField(Monologue, on_delete=models.CASCADE, related_name="recording")
    file = models.FileField(upload_to=recording_upload_to)
    kind = models.CharField(max_length=5, choices=KINDS)
    duration_seconds = models.FloatField()
    # The alignment: queued when the file is stored, finished with the words' times written.
    status = models.CharField(
        max_length=10, choices=Computation.Status.choices, default=Computation.Status.QUEUED
    )
    source = models.CharField(max_length=10, choices=Source.choices, blank=True)
    beam = models.FloatField(
        null=True, blank=True, help_text="The decoder's beam that aligned it (wider: smaller)."
    )
    score = models.FloatField(
        null=True, blank=True, help_text="Acoustic log-likelihood per frame of the alignment."
    )
    error = models.TextField(blank=True, help_text="Why alignment failed.")
    problems = models.JSONField(
        default=list,
        blank=True,
        help_text="How a finished alignment fits badly: [{first, last, what}], words 1-based.",
    )
    task_id = models.CharField(max_length=64, blank=True)
    aligned_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["monologue"]
        constraints = [
            models.CheckConstraint(
                condition=Q(kind__in=["audio", "video"]), name="recording_kind_known"
            ),
            models.CheckConstraint(
                condition=Q(duration_seconds__gt=0), name="recording_duration_positive"
            ),
            models.CheckConstraint(
                condition=Q(status__in=["queued", "running", "finished", "failed"]),
                name="recording_status_known",
            ),
            models.CheckConstraint(
                condition=Q(source__in=["", "aligner", "textgrid", "eaf"]),
                name="recording_source_known",
            ),
            *Computation.status_constraints(
                finished=Q(status="finished") & ~Q(source=""),
                outcome_name="recording_finished_has_source",
                progress_name="recording_progress_within_total",
            ),
            Computation.heartbeat_constraint("recording_heartbeat_has_worker"),
        ]

    def __str__(self) -> str:
        return f"Recording of {self.monologue}"


class LexiconEntry(models.Model):
    """How a word the aligner's dictionary lacks is pronounced in one study (ARPAbet)."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="lexicon")
    word = models.CharField(max_length=100, help_text="Lower case, as it is written.")
    pronunciation = models.CharField(
        max_length=300, help_text="ARPAbet phones separated by spaces: “T UW1 B”."
    )

    class Meta:
        ordering = ["study", "word"]
        verbose_name_plural = "lexicon entries"
        constraints = [
            models.UniqueConstraint(fields=["study", "word"], name="lexicon_word_unique_in_study"),
            models.CheckConstraint(condition=~Q(word=""), name="lexicon_word_not_empty"),
            models.CheckConstraint(
                condition=~Q(pronunciation=""), name="lexicon_pronunciation_not_empty"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.word} /{self.pronunciation}/"


__all__ = [
    "DistractorScene",
    "ImportJob",
    "LexiconEntry",
    "Monologue",
    "ProbePoint",
    "Recording",
    "Scene",
    "SceneObject",
    "Study",
    "StudyChange",
    "Utterance",
    "Word",
]


class StudyMembership(models.Model):
    """A researcher's place in a study: its one owner, a collaborator, or a read-only analyst."""

    OWNER = "owner"
    RESEARCHER = "researcher"
    ANALYST = "analyst"
    ROLES = [(OWNER, "Owner"), (RESEARCHER, "Collaborator"), (ANALYST, "Analyst (read-only)")]
    # Who may change the study's material, settings and data; an analyst only reads.
    WRITERS = (OWNER, RESEARCHER)

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="memberships")
    user = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="study_memberships"
    )
    role = models.CharField(max_length=10, choices=ROLES)
    added_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["study", "user__username"]
        constraints = [
            models.UniqueConstraint(fields=["study", "user"], name="study_membership_once"),
            models.UniqueConstraint(
                fields=["study"], condition=Q(role="owner"), name="study_membership_one_owner"
            ),
            models.CheckConstraint(
                condition=Q(role__in=["owner", "researcher", "analyst"]),
                name="study_membership_role_known",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.study.slug}: {self.user} ({self.role})"
