"""The rating item's forms taken from a model run: each form model's choice per cell and object."""

import json

from django.db import transaction

from modeling.models import ModelRun
from modeling.services.errors import ModelingError
from survey.services.continuations import source_forms_replace


def run_choices(run: ModelRun) -> list:
    """Return the run's referring_forms.choices, or raise ModelingError saying why it has none."""
    if not run.is_finished:
        raise ModelingError([f"Model run {run.pk} has not finished; take the forms once it has."])
    evaluation = json.loads(run.evaluation_json)
    forms = evaluation.get("referring_forms") or {}
    choices = forms.get("choices")
    if not isinstance(choices, list) or not choices:
        raise ModelingError(
            [
                f"Model run {run.pk} chose no referring forms: the study's mentions gave the "
                "form models nothing to learn from when it ran. Start a run with forms."
            ]
        )
    return choices


@transaction.atomic
def rating_forms_take(*, run: ModelRun) -> int:
    """Replace the study's rating forms with the run's choices; return how many were stored."""
    return source_forms_replace(
        study=run.study, choices=run_choices(run), taken_from=f"model run {run.pk}"
    )
