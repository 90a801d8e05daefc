"""The researcher's survey pages: dashboard, settings, the rating set-up, test runs and exports."""

from django.contrib import messages
from django.http import (
    HttpRequest,
    HttpResponse,
)
from django.shortcuts import get_object_or_404, redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from studies.access import study_required
from studies.models import Study
from survey import exports
from survey.audit import audit_record
from survey.errors import RatingProblems
from survey.forms import (
    ContinuationForm,
    ContinuationsFillForm,
    RatingSetupForm,
    SurveySettingsForm,
)
from survey.models import (
    DataAudit,
)
from survey.prolific.forms import ProlificTokenForm
from survey.prolific.selectors import prolific_link_for, prolific_token_set
from survey.rating_selectors import (
    forms_taken_from,
    rating_cells,
    rating_counts,
    rating_on,
)
from survey.selectors.dashboard import dashboard as dashboard_data
from survey.selectors.settings import survey_settings_for
from survey.services.cells import survey_settings_update
from survey.services.continuations import (
    continuation_set,
    continuations_fill,
    rating_setup_update,
)
from survey.signatures import test_run_value
from survey.views.participation import _cookie_flags, cookie_name


@study_required
@require_GET
def dashboard(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the live per-cell counts of a study, recent activity and the test-run link."""
    study = get_object_or_404(Study, slug=slug)
    context = {
        "study": study,
        "data": dashboard_data(study=study),
        "settings": survey_settings_for(study=study),
        "exports": exports.KINDS,
        "ratings": rating_counts(study=study) if rating_on(study=study) else None,
        "prolific": prolific_link_for(study=study),
    }
    template = (
        "survey/_dashboard_stats.html" if request.GET.get("fragment") else "survey/dashboard.html"
    )
    return render(request, template, context)


@study_required
@require_http_methods(["GET", "POST"])
def settings_page(request: HttpRequest, slug: str) -> HttpResponse:
    """Edit the study's survey settings: targets, procedure and the platforms' codes."""
    study = get_object_or_404(Study, slug=slug)
    form = SurveySettingsForm(request.POST or None, instance=survey_settings_for(study=study))
    if request.method == "POST" and form.is_valid():
        survey_settings_update(study=study, **form.cleaned_data)
        messages.success(request, "Survey settings saved; the condition cells follow them.")
        return redirect("survey:settings", study.slug)
    status = 400 if form.is_bound else 200
    link = prolific_link_for(study=study)
    context = {
        "study": study,
        "form": form,
        "prolific_link": link,
        "prolific_token_set": prolific_token_set(link),
        "prolific_token_form": ProlificTokenForm(),
    }
    return render(request, "survey/settings.html", context, status=status)


def _rating_page(
    request: HttpRequest, study: Study, *, setup=None, problems=(), status: int = 200
) -> HttpResponse:
    """Render the rating set-up: what participants answer, the sources, every cell's continuation."""
    settings = survey_settings_for(study=study)
    setup = setup or RatingSetupForm(
        initial={"items": settings.items, "sources": settings.rating_sources}
    )
    context = {
        "study": study,
        "setup": setup,
        "problems": problems,
        "cells": rating_cells(study=study),
        "objects": list(study.scene_objects.order_by("order")),
        "sources": settings.rating_sources,
        "taken_from": forms_taken_from(study=study),
    }
    return render(request, "survey/rating_setup.html", context, status=status)


@study_required
@require_http_methods(["GET", "POST"])
def rating_setup(request: HttpRequest, slug: str) -> HttpResponse:
    """Set up the rating item: what participants answer and which form sources it compares."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "GET":
        return _rating_page(request, study)
    setup = RatingSetupForm(request.POST)
    if not setup.is_valid():
        return _rating_page(request, study, setup=setup, status=400)
    try:
        rating_setup_update(study=study, **setup.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, setup=setup, problems=error.problems, status=400)
    messages.success(request, "Rating settings saved.")
    return redirect("survey:rating", study.slug)


@study_required
@require_POST
def rating_continuation(request: HttpRequest, slug: str) -> HttpResponse:
    """Store one cell's continuation: its object, the object's name and the sentence."""
    study = get_object_or_404(Study, slug=slug)
    form = ContinuationForm(request.POST)
    if not form.is_valid():
        problems = [
            f"{form[name].label}: {' '.join(errors)}" for name, errors in form.errors.items()
        ]
        return _rating_page(request, study, problems=problems, status=400)
    try:
        continuation_set(study=study, **form.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, problems=error.problems, status=400)
    data = form.cleaned_data
    messages.success(request, f"Continuation of {data['monologue']} prefix {data['prefix']} saved.")
    return redirect(
        f"{reverse('survey:rating', args=[study.slug])}#cell-{data['monologue']}-{data['prefix']}"
    )


@study_required
@require_POST
def rating_continuations_fill(request: HttpRequest, slug: str) -> HttpResponse:
    """Give every cell the same continuation (those without one, or all of them)."""
    study = get_object_or_404(Study, slug=slug)
    form = ContinuationsFillForm(request.POST)
    if not form.is_valid():
        problems = [
            f"{form[name].label}: {' '.join(errors)}" for name, errors in form.errors.items()
        ]
        return _rating_page(request, study, problems=problems, status=400)
    try:
        filled = continuations_fill(study=study, **form.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, problems=error.problems, status=400)
    messages.success(request, f"Continuation given to {filled} cells.")
    return redirect("survey:rating", study.slug)


@study_required(write=True)
@require_GET
def test_run(request: HttpRequest, slug: str) -> HttpResponse:
    """Open the study as a flagged test participant that is never counted."""
    study = get_object_or_404(Study, slug=slug)
    url = reverse("survey:entry", args=[study.slug])
    response = redirect(f"{url}?test={test_run_value(study)}")
    # A test run must start afresh, not resume an earlier test participant of this browser.
    response.delete_cookie(cookie_name(study), samesite=_cookie_flags()["samesite"])
    return response


@study_required
@require_GET
def export(request: HttpRequest, slug: str, kind: str) -> HttpResponse:
    """Download one of the study's CSV exports."""
    study = get_object_or_404(Study, slug=slug)
    if kind not in exports.KINDS:
        return HttpResponse("Unknown export.", status=404, content_type="text/plain")
    response = HttpResponse(content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-{exports.KINDS[kind]}"'
    rows = exports.write(kind=kind, study=study, stream=response)
    audit_record(
        study=study,
        action=DataAudit.Action.EXPORT,
        user=request.user,
        detail=f"{exports.KINDS[kind]}: {rows} row(s).",
    )
    return response
