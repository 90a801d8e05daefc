"""Read queries of modeling: the study's engine tables (the one ORM to DataFrame bridge) and runs."""

import pandas as pd
from django.contrib.auth import get_user_model
from django.db import connection
from django.db.models import Exists, OuterRef, QuerySet
from django.urls import reverse
from rest_framework.authtoken.models import Token

from annotator.models import Adjudication, Submission
from annotator.selectors import (
    SubmittedAnnotations,
    agreement_summary,
    gold_statuses,
    linguistic_table,
)
from core.roles import role_flags_sql, roles_from_flags
from modeling.engine.forms import forms_from_mentions
from modeling.engine.inputs import FORMS_COLUMNS, LINGUISTIC_COLUMNS
from modeling.models import ImportedStatus, ModelRun, StudyPlan
from studies.computations import computation_status
from studies.models import SceneObject, Study
from studies.steps import step_frame, study_has_inner_probe_points, study_steps
from survey.models import Participant, State
from survey.selectors.exports import responses_table
from survey.selectors.settings import survey_settings_for


def engine_tables(*, study: Study, source: str = "gold") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Return the study's linguistic and responses tables in the engine's input format."""
    if source == ModelRun.Source.IMPORTED:
        return imported_linguistic_table(study=study), responses_table(study=study)
    return linguistic_table(study=study, source=source), responses_table(study=study)


def forms_table(*, study: Study, source: str = "gold") -> pd.DataFrame:
    """Return the study's counted referring expressions with their forms, as forms.csv rows.

    Step 24's rule over the submitted annotations (half of a monologue's submitting annotators
    marked the span for the object); with source "gold" an adjudicated status decides whether
    the object is mentioned. An imported study has no mentions, hence no rows.
    """
    if source == ModelRun.Source.IMPORTED:
        return pd.DataFrame(columns=list(FORMS_COLUMNS))
    mentions, utterances, _ = SubmittedAnnotations(study).engine_inputs
    gold = gold_statuses(study=study) if source == ModelRun.Source.GOLD else {}
    gold_frame = pd.DataFrame(
        [(m, u, o, status) for (m, u, o), status in gold.items()],
        columns=["monologue", "utterance", "object", "status"],
    )
    # With probe points inside utterances an expression belongs to the step its span ends in.
    steps = (
        step_frame(study_steps(study=study)) if study_has_inner_probe_points(study=study) else None
    )
    return forms_from_mentions(mentions, utterances, gold=gold_frame, steps=steps)


def imported_linguistic_table(*, study: Study) -> pd.DataFrame:
    """Return the study's imported linguistic table (empty if none) as linguistic.csv rows."""
    rows = (
        ImportedStatus.objects.filter(utterance__monologue__study=study)
        .order_by()
        .values_list(
            "utterance__monologue__slug", "utterance__order", "scene_object__slug", "n", "m", "t"
        )
    )
    frame = pd.DataFrame(list(rows), columns=list(LINGUISTIC_COLUMNS))
    frame = frame.astype({"monologue": str, "utterance": int, "object": str})
    return frame.sort_values(["monologue", "utterance", "object"], kind="mergesort").reset_index(
        drop=True
    )


def default_source(*, study: Study) -> str:
    """Return the linguistic source a run of study starts from: its imported table, if any."""
    if ImportedStatus.objects.filter(utterance__monologue__study=study).exists():
        return ModelRun.Source.IMPORTED.value
    return ModelRun.Source.GOLD.value


def target_per_cell(*, study: Study) -> int:
    """Return the participants per monologue x prefix cell that the study's survey aims for."""
    return survey_settings_for(study=study).target_per_cell


def training_studies(*, exclude: Study) -> QuerySet[Study]:
    """Return the studies other than exclude that have linguistic statuses and survey responses.

    A cheap test of what engine_tables would find (a submitted monologue or a current gold
    status, and a completed participant that is not a test run), for the run form's choices.
    """
    return (
        Study.objects.exclude(pk=exclude.pk)
        .filter(
            Exists(
                Submission.objects.filter(
                    monologue__study=OuterRef("pk"), state=Submission.State.SUBMITTED
                )
            )
            | Exists(
                Adjudication.objects.filter(
                    utterance__monologue__study=OuterRef("pk"), is_current=True
                ).exclude(status="")
            )
            | Exists(ImportedStatus.objects.filter(utterance__monologue__study=OuterRef("pk"))),
            Exists(
                Participant.objects.filter(
                    study=OuterRef("pk"), state=State.COMPLETED, is_test=False
                )
            ),
        )
        .order_by("slug")
    )


def annotator_agreement(*, study: Study) -> dict | None:
    """Return the annotators' kappas on the study's linguistic statuses, or None if undefined."""
    summary = agreement_summary(study=study)
    if not summary.pop("available"):
        return None
    return summary


def model_runs_for_study(*, study: Study) -> QuerySet[ModelRun]:
    """Return the study's runs, newest first, without their (large) evaluation."""
    return (
        ModelRun.objects.filter(study=study)
        .defer("evaluation_json", "inputs")
        .select_related("created_by", "study")
        .order_by("-created_at", "-id")
    )


def model_run_find(*, study: Study, fingerprint: str, parameters: dict) -> ModelRun | None:
    """Return the run of study on this data with these parameters, if there is one."""
    return ModelRun.objects.filter(study=study, fingerprint=fingerprint, **parameters).first()


def model_run_get(*, study: Study, pk: int) -> ModelRun | None:
    """Return run pk of study, or None (without the inputs a queued run keeps for its worker)."""
    return (
        ModelRun.objects.filter(study=study, pk=pk)
        .defer("inputs")
        .select_related("study", "created_by")
        .first()
    )


def model_run_for_robot(*, pk: int) -> ModelRun | None:
    """Return finished run pk with only the fields a robot's observe call needs, or None."""
    return (
        ModelRun.objects.filter(pk=pk, status=ModelRun.Status.FINISHED)
        .only("id", "table", "object_slugs", "form_tree", "table_mm")
        .order_by()  # the default ordering would join the study to order a single row
        .first()
    )


def token_with_robot_run(*, key: str, run: object) -> Token | None:
    """Return token key with its user and, if run is an id, finished run `run` or None as robot_run.

    What a robot's observe call needs, its credential, the user's roles and the run it names, in
    one statement written out: the observe target (p95 < 10 ms with 50 robots,
    benchmarks/modeling_api.py) is met in server time only this way; composing it with the ORM
    cost more than running it. Every table and column name comes from the models.
    """
    look_up_run = isinstance(run, int) and not isinstance(run, bool)
    User = get_user_model()
    quote = connection.ops.quote_name
    users, tokens, runs = (m._meta for m in (User, Token, ModelRun))

    def column(meta, name: str) -> str:
        return quote(meta.get_field(name).column)

    run_columns = (
        f"r.{column(runs, 'table')} AS run_table, r.{column(runs, 'object_slugs')} AS run_objects, "
        f"r.{column(runs, 'form_tree')} AS run_form_tree, "
        f"r.{column(runs, 'table_mm')} AS run_table_mm"
        if look_up_run
        else "NULL AS run_table, NULL AS run_objects, NULL AS run_form_tree, NULL AS run_table_mm"
    )
    flags, flag_params = role_flags_sql("u")  # the observe permission's roles, in the same row
    found = list(
        User.objects.raw(
            f"SELECT u.*, {flags}, {run_columns} FROM {quote(tokens.db_table)} t "
            f"JOIN {quote(users.db_table)} u "
            f"ON u.{quote(users.pk.column)} = t.{column(tokens, 'user')} "
            f"LEFT JOIN {quote(runs.db_table)} r "
            f"ON r.{quote(runs.pk.column)} = %s AND r.{column(runs, 'status')} = %s "
            f"WHERE t.{column(tokens, 'key')} = %s",
            [*flag_params, run if look_up_run else None, ModelRun.Status.FINISHED, key],
        )
    )
    if not found:
        return None
    user = found[0]
    roles_from_flags(user)
    token = Token.from_db(User.objects.db, ["key", "user_id"], [key, user.pk])
    token.user = user
    if look_up_run:
        # Extra columns of a raw query come as the database sends them: decode them as the
        # fields would.
        # from_db takes the values in the model's field order, whatever order the names are in.
        read = {
            "id": run,
            "table": user.run_table,
            "object_slugs": user.run_objects,
            "form_tree": user.run_form_tree,
            "table_mm": user.run_table_mm,
        }
        names = [f.attname for f in runs.concrete_fields if f.attname in read]
        token.robot_run = (
            None
            if user.run_table is None
            else ModelRun.from_db(
                User.objects.db,
                names,
                [
                    read[name]
                    if name == "id"
                    else runs.get_field(name).from_db_value(read[name], None, connection)
                    for name in names
                ],
            )
        )
    return token


def study_object_slugs(*, study: Study) -> list[str]:
    """Return the slugs of the study's scene objects in their order."""
    return list(
        SceneObject.objects.filter(study=study).order_by("order").values_list("slug", flat=True)
    )


def plans_for_study(*, study: Study, finished: bool = False) -> QuerySet[StudyPlan]:
    """Return the study's plans (only the finished ones with finished), newest first."""
    plans = StudyPlan.objects.filter(study=study)
    if finished:
        plans = plans.filter(status=StudyPlan.Status.FINISHED)
    return plans.select_related("created_by", "study").order_by("-created_at", "-id")


def plan_get(*, study: Study, pk: int) -> StudyPlan | None:
    """Return plan pk of study, or None."""
    return StudyPlan.objects.filter(study=study, pk=pk).select_related("study", "run").first()


def progress_text(row: ModelRun | StudyPlan) -> str:
    """Return a run's or plan's progress in words ('csf_ml folds 12 of 32'), '' if none yet."""
    stage, done, total = row.progress_stage, row.progress_done, row.progress_total
    if isinstance(row, StudyPlan):
        if not total:
            return ""
        where = f" ({stage})" if stage and stage != "starting" else ""
        return f"simulated studies {done} of {total}{where}"
    if not stage or stage == "starting" or not total:
        return stage
    return f"{stage} {done} of {total}"


def background_status(row: ModelRun | StudyPlan, *, url: str) -> dict:
    """Return what the status endpoint and the waiting page show of a run or plan."""
    status = computation_status(
        row,
        progress=progress_text(row),
        hint="Runs and plans are computed by a worker beside the web server:",
        url=url,
    )
    return status | {"error": row.error if row.status == ModelRun.Status.FAILED else ""}


STATUS_FIELDS = (
    "id", "study_id", "status", "error", "created_at",
    "progress_stage", "progress_done", "progress_total", "progress_at",
)  # fmt: skip


def model_run_status(*, study: Study, pk: int) -> dict | None:
    """Return the status of run pk of study (state, progress, error), or None."""
    run = ModelRun.objects.filter(study=study, pk=pk).only(*STATUS_FIELDS).order_by().first()
    if run is None:
        return None
    return background_status(run, url=reverse("modeling:report", args=[study.slug, pk]))


def plan_status(*, study: Study, pk: int) -> dict | None:
    """Return the status of plan pk of study (state, progress, error), or None."""
    plan = StudyPlan.objects.filter(study=study, pk=pk).only(*STATUS_FIELDS).order_by().first()
    if plan is None:
        return None
    return background_status(plan, url=reverse("modeling:plan_detail", args=[study.slug, pk]))
