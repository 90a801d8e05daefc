"""Read queries of modeling: the study's engine tables (the one ORM to DataFrame bridge) and runs."""

import pandas as pd
from django.db.models import QuerySet

from annotator.selectors import linguistic_table
from modeling.models import ModelRun
from studies.models import SceneObject, Study
from survey.selectors import responses_table


def engine_tables(*, study: Study, source: str = "gold") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Return the study's linguistic and responses tables in the engine's input format."""
    return linguistic_table(study=study, source=source), responses_table(study=study)


def model_runs_for_study(*, study: Study) -> QuerySet[ModelRun]:
    """Return the study's runs, newest first, without their (large) evaluation."""
    return (
        ModelRun.objects.filter(study=study)
        .defer("evaluation_json")
        .select_related("created_by", "study")
        .order_by("-created_at", "-id")
    )


def model_run_find(*, study: Study, fingerprint: str, parameters: dict) -> ModelRun | None:
    """Return the run of study on this data with these parameters, if there is one."""
    return ModelRun.objects.filter(study=study, fingerprint=fingerprint, **parameters).first()


def model_run_get(*, study: Study, pk: int) -> ModelRun | None:
    """Return run pk of study, or None."""
    return ModelRun.objects.filter(study=study, pk=pk).select_related("study", "created_by").first()


def model_run_for_robot(*, pk: int) -> ModelRun | None:
    """Return finished run pk with only the fields a robot's observe call needs, or None."""
    return (
        ModelRun.objects.filter(pk=pk, status=ModelRun.Status.FINISHED)
        .only("id", "table", "object_slugs")
        .order_by()  # the default ordering would join the study to order a single row
        .first()
    )


def study_object_slugs(*, study: Study) -> list[str]:
    """Return the slugs of the study's scene objects in their order."""
    return list(
        SceneObject.objects.filter(study=study).order_by("order").values_list("slug", flat=True)
    )
