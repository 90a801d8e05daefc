"""The rating set-up's button that takes the forms of a study's model run."""

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect
from django.views.decorators.http import require_POST

from modeling import selectors
from modeling.engine.problems import Problems
from modeling.forms import RatingFormsForm
from modeling.rating_forms import rating_forms_take
from studies.access import study_required
from studies.models import Study


@study_required
@require_POST
def rating_forms(request: HttpRequest, slug: str) -> HttpResponse:
    """Take the rating item's forms from one of the study's finished model runs."""
    study = get_object_or_404(Study, slug=slug)
    form = RatingFormsForm(request.POST)
    run = (
        selectors.model_run_get(study=study, pk=form.cleaned_data["run"])
        if form.is_valid()
        else None
    )
    if run is None:
        messages.error(request, "Choose one of the study's model runs.")
        return redirect("survey:rating", study.slug)
    try:
        stored = rating_forms_take(run=run)
    except Problems as error:
        for problem in error.problems[:10]:
            messages.error(request, problem)
        return redirect("survey:rating", study.slug)
    messages.success(request, f"{stored} forms taken from model run {run.pk}.")
    return redirect("survey:rating", study.slug)
