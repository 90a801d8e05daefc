"""Model runs: one training and evaluation of a study's Cognitive Status Filter, kept for good."""

import json

from django.db import models
from django.db.models import F, Q
from django.db.models.lookups import Range
from django.urls import reverse

from modeling.engine.inputs import SUM_TOLERANCE
from modeling.engine.results import EvaluationResult
from studies.models import Computation, SceneObject, Study, Utterance


class ModelRun(Computation):
    class Fsm(models.TextChoices):
        W = "W", "W: memoryless (T → I, M → A, N → F)"
        D = "D", "D: one-step decay when not mentioned"

    class Q1Only(models.TextChoices):
        IN_FOCUS = "in_focus", "In focus (the paper's coding)"
        EXCLUDE = "exclude", "Excluded (drop the datapoint)"

    class Source(models.TextChoices):
        GOLD = "gold", "Adjudicated gold where set, else the annotators' mean"
        MEAN = "mean", "Annotators' mean only (adjudications ignored)"
        IMPORTED = "imported", "The imported linguistic table (import_engine_data), as read"

    class TrainOn(models.TextChoices):
        THIS = "this", "This study (leave-one-out, the paper's protocol)"
        OTHER = "other", "Other studies (trained there, tested on this study)"
        BOTH = "both", "Both: other studies' models beside this study's leave-one-out ones"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="model_runs")
    alpha = models.FloatField(default=0.0, help_text="Additive smoothing of the CSF table.")
    fsm = models.CharField(max_length=1, choices=Fsm.choices, default=Fsm.W)
    q1_only = models.CharField(max_length=10, choices=Q1Only.choices, default=Q1Only.IN_FOCUS)
    seed = models.PositiveIntegerField(default=0, help_text="Seeds the random baseline.")
    source = models.CharField(max_length=8, choices=Source.choices, default=Source.GOLD)
    bootstrap = models.PositiveIntegerField(default=1000, help_text="Bootstrap replicates.")
    ml_alpha = models.FloatField(
        default=0.0, help_text="Dirichlet smoothing of the maximum-likelihood CSF (csf_ml)."
    )
    train_on = models.CharField(max_length=5, choices=TrainOn.choices, default=TrainOn.THIS)
    trained_on = models.JSONField(
        default=list,
        blank=True,
        help_text=(
            "The other studies the run was trained on, in order: slug, title, fingerprint and "
            "the sha256 of each of their two engine CSVs; empty when trained on this study only."
        ),
    )
    train_fingerprint = models.CharField(
        max_length=64,
        blank=True,
        help_text="sha256 of the training studies' fingerprints in order; empty for this study.",
    )
    protocol = models.PositiveSmallIntegerField(
        default=1, help_text="Version of the evaluation protocol the run was computed with."
    )
    fingerprint = models.CharField(
        max_length=64,
        help_text="sha256 of linguistic.csv and responses.csv as the engine wrote them.",
    )
    error = models.TextField(blank=True, help_text="The input problems of a failed run.")
    error_unexpected = models.BooleanField(
        default=False,
        help_text="The run failed for another reason than its data; running it again retries it.",
    )
    task_id = models.CharField(
        max_length=64, blank=True, help_text="The background task that computes the run."
    )
    inputs = models.JSONField(
        null=True,
        blank=True,
        help_text=(
            "The engine CSVs as they were when the run was queued (and its training sets'), "
            "which the background task evaluates; emptied once it is done."
        ),
    )
    # The engine's evaluation.json, byte for byte: a JSONField on PostgreSQL (jsonb) would
    # reorder its keys, and the download must equal what the command line writes.
    evaluation_json = models.TextField(blank=True)
    table = models.JSONField(
        null=True, blank=True, help_text="table[s'][l][s], trained on all data."
    )
    counts = models.JSONField(null=True, blank=True, help_text="C[s'][l][s] of protocol step 4.")
    form_tree = models.JSONField(
        null=True,
        blank=True,
        help_text="The form tree (rfs_tree) fitted on all counted expressions, for observe; "
        "empty when the run had no forms.",
    )
    table_mm = models.JSONField(
        null=True,
        blank=True,
        help_text="table_mm[s'][(l, c)][s] with cues (protocol step 23), trained on all data, for "
        "observe with cues; empty when the run had no cues.",
    )
    object_slugs = models.JSONField(
        default=list,
        blank=True,
        help_text="Slugs of the study's scene objects the run was trained on, in their order.",
    )
    agreement = models.JSONField(
        null=True,
        blank=True,
        help_text=(
            "The annotators' agreement on linguistic statuses when the run was made (Fleiss' "
            "and pairwise Cohen's kappa); empty with fewer than two annotators."
        ),
    )
    n_participants = models.PositiveIntegerField(default=0)
    n_excluded = models.PositiveIntegerField(default=0)
    n_predictions = models.PositiveIntegerField(default=0)
    computed_with = models.JSONField(
        default=dict,
        blank=True,
        help_text=(
            "Versions of the numerical libraries and the project's commit the run was computed "
            "with; empty for runs made before they were recorded."
        ),
    )

    class Meta(Computation.Meta):
        constraints = [
            # Same data and same parameters give the same numbers, so one run is enough.
            models.UniqueConstraint(
                fields=[
                    "study",
                    "fingerprint",
                    "alpha",
                    "fsm",
                    "q1_only",
                    "seed",
                    "source",
                    "bootstrap",
                    "ml_alpha",
                    "train_on",
                    "train_fingerprint",
                    "protocol",
                ],
                name="model_run_unique_data_and_parameters",
            ),
            models.CheckConstraint(condition=Q(alpha__gte=0), name="model_run_alpha_not_negative"),
            models.CheckConstraint(
                condition=Q(ml_alpha__gte=0), name="model_run_ml_alpha_not_negative"
            ),
            models.CheckConstraint(
                condition=Q(train_on="this", train_fingerprint="")
                | (Q(train_on__in=["other", "both"]) & ~Q(train_fingerprint="")),
                name="model_run_trained_elsewhere_has_fingerprint",
            ),
            models.CheckConstraint(condition=Q(fsm__in=["W", "D"]), name="model_run_fsm_known"),
            models.CheckConstraint(
                condition=Q(q1_only__in=["in_focus", "exclude"]), name="model_run_q1_only_known"
            ),
            models.CheckConstraint(
                condition=Q(source__in=["mean", "gold", "imported"]),
                name="model_run_source_known",
            ),
            *Computation.status_constraints(
                finished=Q(status="finished", table__isnull=False, counts__isnull=False)
                & ~Q(evaluation_json=""),
                outcome_name="model_run_finished_has_results_failed_has_error",
                progress_name="model_run_progress_within_total",
            ),
            Computation.heartbeat_constraint("model_run_heartbeat_has_worker"),
        ]

    def __str__(self) -> str:
        return f"Run {self.pk} of {self.study.slug} ({self.parameters_label})"

    def get_absolute_url(self) -> str:
        return reverse("modeling:report", args=[self.study.slug, self.pk])

    @property
    def parameters(self) -> dict:
        """Return the run's parameters as model_run_create takes them."""
        return {
            "alpha": self.alpha,
            "fsm": self.fsm,
            "q1_only": self.q1_only,
            "seed": self.seed,
            "source": self.source,
            "bootstrap": self.bootstrap,
            "ml_alpha": self.ml_alpha,
        }

    @property
    def parameters_label(self) -> str:
        """Return the parameters in a short human-readable form."""
        label = (
            f"alpha={self.alpha:g}, FSM {self.fsm}, Q1-only {self.q1_only}, seed {self.seed}, "
            f"{self.source}, bootstrap {self.bootstrap}"
        )
        if self.ml_alpha:
            label += f", ML smoothing {self.ml_alpha:g}"
        if self.train_on != self.TrainOn.THIS:
            studies = ", ".join(entry["study"] for entry in self.trained_on)
            label += f", trained on {studies}" + (
                " and this study" if self.train_on == "both" else ""
            )
        return label

    @property
    def evaluation(self) -> EvaluationResult:
        """Return the evaluation.json of a finished run as the engine's result."""
        return EvaluationResult.from_dict(json.loads(self.evaluation_json))


class ImportedStatus(models.Model):
    """One row of an imported linguistic.csv: (pN, pM, pT) of an utterance x object, as read.

    The numbers are kept as the engine read them (fractional, not normalised), so the study's
    "imported" source writes back a linguistic.csv the engine reads exactly as the original.
    """

    utterance = models.ForeignKey(Utterance, on_delete=models.CASCADE, related_name="+")
    scene_object = models.ForeignKey(SceneObject, on_delete=models.CASCADE, related_name="+")
    n = models.FloatField(help_text="Probability of N (not mentioned).")
    m = models.FloatField(help_text="Probability of M (mentioned, not topic).")
    t = models.FloatField(help_text="Probability of T (topic).")

    class Meta:
        constraints = [
            models.UniqueConstraint(
                fields=["utterance", "scene_object"], name="imported_status_one_per_cell"
            ),
            models.CheckConstraint(
                condition=Q(n__gte=0, m__gte=0, t__gte=0),
                name="imported_status_not_negative",
            ),
            models.CheckConstraint(
                condition=Range(F("n") + F("m") + F("t"), (1 - SUM_TOLERANCE, 1 + SUM_TOLERANCE)),
                name="imported_status_sums_to_one",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.utterance_id} x {self.scene_object_id}: {self.n:g}/{self.m:g}/{self.t:g}"


class StudyPlan(Computation):
    """A simulated power curve for a study: how many participants per cell a test needs."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="plans")
    run = models.ForeignKey(
        ModelRun,
        null=True,
        blank=True,
        on_delete=models.SET_NULL,
        related_name="plans",
        help_text="The pilot run the plan simulates; empty for the simulator's defaults.",
    )
    parameters = models.JSONField(help_text="What plan_create was given (grid, replicates, …).")
    status = models.CharField(
        max_length=10, choices=Computation.Status.choices, default=Computation.Status.FINISHED
    )
    error = models.TextField(blank=True, help_text="Why a failed plan failed.")
    task_id = models.CharField(
        max_length=64, blank=True, help_text="The background task that computes the plan."
    )
    result = models.JSONField(
        null=True, blank=True, help_text="The engine's plan.json (schema givenness.plan/1)."
    )

    class Meta(Computation.Meta):
        constraints = [
            *Computation.status_constraints(
                finished=Q(status="finished", result__isnull=False),
                outcome_name="study_plan_finished_has_result_failed_has_error",
                progress_name="study_plan_progress_within_total",
            ),
            Computation.heartbeat_constraint("study_plan_heartbeat_has_worker"),
        ]

    def __str__(self) -> str:
        return f"Plan {self.pk} of {self.study.slug}"

    def get_absolute_url(self) -> str:
        return reverse("modeling:plan_detail", args=[self.study.slug, self.pk])

    @property
    def answer(self) -> str:
        """Return the plan's one-line answer ('' until it is finished)."""
        return (self.result or {}).get("answer", "")

    @property
    def source_label(self) -> str:
        """Return what the plan simulates, in words."""
        if self.parameters.get("source") == "simulator":
            return "the simulator's defaults"
        return f"run #{self.run_id}" if self.run_id else "a deleted run"
