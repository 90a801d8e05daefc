"""Modeling's pages of the rating item: forms taken from a run, the rating comparison's plan."""

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_GET, require_POST

from modeling import selectors
from modeling.engine.problems import Problems
from modeling.forms import RatingFormsForm, RatingPlanForm
from modeling.rating_forms import rating_forms_take
from modeling.rating_plans import rating_pilot, rating_plan_make
from modeling.services.errors import ModelingError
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


@study_required(write=False)
@require_GET
def rating_plan(request: HttpRequest, slug: str) -> HttpResponse:
    """Plan the rating comparison: power by participants per cell, from a pilot's ratings."""
    study = get_object_or_404(Study, slug=slug)
    pilot = rating_pilot(study=study)
    form = RatingPlanForm(request.GET or None, pilot=pilot)
    plan, problems = None, []
    if form.is_valid():
        data = form.cleaned_data
        try:
            plan = rating_plan_make(
                study=study,
                means=form.means(),
                sd=data["sd"],
                cell_sd=data["cell_sd"],
                grid=data["grid"],
                replicates=data["replicates"],
                pair=(data["a"], data["b"]),
                power=data["power"],
                seed=data["seed"],
            )
        except ModelingError as error:
            problems = error.problems
    context = {"study": study, "form": form, "pilot": pilot, "plan": plan, "problems": problems}
    status = 400 if problems or form.errors else 200
    return render(request, "modeling/rating_plan.html", context, status=status)
