"""Researchers' pages of modeling: a study's runs, starting one, the report, downloads, plans."""

from csp.constants import SELF, UNSAFE_INLINE
from csp.decorators import csp_replace
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from modeling import figures, selectors
from modeling.forms import CompareForm, ModelRunForm, PlanForm
from modeling.models import ModelRun, StudyPlan
from modeling.reports import comparison, downloads, figure_files, page, shown
from modeling.services.data import forms_export
from modeling.services.errors import ModelingError
from modeling.services.plans import plan_enqueue
from modeling.services.runs import model_run_enqueue
from studies.access import study_required
from studies.models import Study

# A run never changes, so its files may be cached for as long as the browser likes.
IMMUTABLE = "private, max-age=31536000, immutable"


def _study_page(
    request: HttpRequest, study: Study, form: ModelRunForm, problems=()
) -> HttpResponse:
    runs = list(selectors.model_runs_for_study(study=study))
    finished = [run for run in runs if run.is_finished]
    compare = CompareForm(
        runs=finished,
        initial={"a": finished[1].pk, "b": finished[0].pk} if len(finished) > 1 else None,
    )
    return render(
        request,
        "modeling/study.html",
        {
            "study": study,
            "form": form,
            "problems": problems,
            "runs": runs,
            "compare_form": compare,
            "can_compare": len(finished) > 1,
            "latest_plan": selectors.plans_for_study(study=study, finished=True).first(),
        },
        status=400 if problems or form.errors else 200,
    )


@study_required
@require_GET
def export_forms(request: HttpRequest, slug: str) -> HttpResponse:
    """Download forms.csv: the counted referring expressions (with gold where set, or without)."""
    study = get_object_or_404(Study, slug=slug)
    source = "mean" if request.GET.get("source") == "mean" else "gold"
    response = HttpResponse(
        forms_export(study=study, source=source), content_type="text/csv; charset=utf-8"
    )
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-forms-{source}.csv"'
    return response


@study_required
@require_GET
def study_modeling(request: HttpRequest, slug: str) -> HttpResponse:
    """List the study's model runs with the form that starts a new one."""
    study = get_object_or_404(Study, slug=slug)
    return _study_page(request, study, ModelRunForm(study=study))


@study_required(write=False)
@require_POST
def run_create(request: HttpRequest, slug: str) -> HttpResponse:
    """Train and evaluate the study's current data, then show the report (or the problems)."""
    study = get_object_or_404(Study, slug=slug)
    form = ModelRunForm(request.POST, study=study)
    if not form.is_valid():
        return _study_page(request, study, form)
    try:
        run = model_run_enqueue(study=study, user=request.user, **form.cleaned_data)
    except ModelingError as error:
        return _study_page(request, study, form, error.problems)
    return redirect(run)


def _run(slug: str, pk: int, *, finished: bool = True) -> ModelRun:
    study = get_object_or_404(Study, slug=slug)
    run = selectors.model_run_get(study=study, pk=pk)
    if run is None or (finished and not run.is_finished):
        raise Http404("No such finished model run.")
    return run


@study_required
@require_GET
def report(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Show a run's report, its progress while it is queued or running, or why it failed."""
    run = _run(slug, pk, finished=False)
    if run.is_pending:
        status = selectors.model_run_status(study=run.study, pk=run.pk)
        return render(
            request,
            "modeling/run_pending.html",
            {"run": run, "study": run.study, "status": status, "status_url": _status_url(run)},
        )
    if not run.is_finished:
        return render(request, "modeling/run_failed.html", {"run": run, "study": run.study})
    return render(request, "modeling/report.html", page.report_context(run))


def _status_url(row) -> str:
    name = "modeling:plan_status" if isinstance(row, StudyPlan) else "modeling:run_status"
    return reverse(name, args=[row.study.slug, row.pk])


def _status_json(status: dict | None, missing: str) -> JsonResponse:
    """Return a state as JSON that no cache keeps, or a 404 saying what is missing."""
    if status is None:
        return JsonResponse({"detail": missing}, status=404)
    return JsonResponse(status, headers={"Cache-Control": "no-store"})


@study_required
@require_GET
def run_status(request: HttpRequest, slug: str, pk: int) -> JsonResponse:
    """Return a run's state and progress as JSON, for its page to follow without reloading."""
    study = get_object_or_404(Study, slug=slug)
    return _status_json(selectors.model_run_status(study=study, pk=pk), "No such model run.")


@study_required
@require_GET
def plan_status(request: HttpRequest, slug: str, pk: int) -> JsonResponse:
    """Return a plan's state and progress as JSON, for its page to follow without reloading."""
    study = get_object_or_404(Study, slug=slug)
    return _status_json(selectors.plan_status(study=study, pk=pk), "No such plan.")


@study_required
@require_GET
def report_download(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Download the report as one self-contained HTML file."""
    run = _run(slug, pk)
    response = HttpResponse(page.standalone_html(run), content_type="text/html; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{slug}-run-{pk}-report.html"'
    response["Cache-Control"] = IMMUTABLE
    return response


@study_required
@require_GET
# matplotlib styles every element of an SVG inline: allowed where such a figure is opened on
# its own, a document of the app's making without script.
@csp_replace({"style-src": [SELF, UNSAFE_INLINE]})
def figure(request: HttpRequest, slug: str, pk: int, name: str, fmt: str) -> HttpResponse:
    """Return one of the report's figures as SVG, PNG or PDF."""
    run = _run(slug, pk)
    try:
        data = figure_files.figure_bytes(run, name, fmt)
    except figures.UnknownFigure as error:
        raise Http404(str(error)) from None
    response = HttpResponse(data, content_type=figures.FORMATS[fmt])
    if request.GET.get("download"):
        response["Content-Disposition"] = f'attachment; filename="{slug}-run-{pk}-{name}.{fmt}"'
    response["Cache-Control"] = IMMUTABLE
    return response


@study_required
@require_GET
def table_csv(request: HttpRequest, slug: str, pk: int, name: str) -> HttpResponse:
    """Return one of the report's tables as CSV."""
    run = _run(slug, pk)
    if name not in downloads.CSV_TABLES and name not in downloads.CUE_CSV_TABLES:
        raise Http404(f"unknown table {name!r}")
    evaluation = shown.shown_evaluation(run)
    if name in downloads.CUE_CSV_TABLES and evaluation.table_mm is None:
        raise Http404(f"run {pk} has no table {name!r}: it was evaluated without cues")
    response = HttpResponse(
        downloads.csv_table(evaluation, name), content_type="text/csv; charset=utf-8"
    )
    response["Content-Disposition"] = f'attachment; filename="{slug}-run-{pk}-{name}.csv"'
    return response


@study_required
@require_GET
def evaluation_json(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Return the run's evaluation.json exactly as the engine wrote it."""
    run = _run(slug, pk)
    response = HttpResponse(run.evaluation_json, content_type="application/json")
    response["Content-Disposition"] = f'attachment; filename="{slug}-run-{pk}-evaluation.json"'
    return response


@study_required
@require_GET
def model_json(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Return the trained filter as model.json (uniform prior, or ?prior=informed)."""
    run = _run(slug, pk)
    prior = request.GET.get("prior", "uniform")
    if prior not in downloads.PRIORS:
        return JsonResponse({"detail": "prior must be 'uniform' or 'informed'."}, status=400)
    response = JsonResponse(downloads.model_dict(run, prior), json_dumps_params={"indent": 1})
    # Both priors' files may be saved into one folder: the name says which is which.
    response["Content-Disposition"] = (
        f'attachment; filename="{slug}-run-{pk}-model-{prior}-prior.json"'
    )
    return response


@study_required
@require_GET
def compare(request: HttpRequest, slug: str) -> HttpResponse:
    """Show two finished runs of the study side by side."""
    study = get_object_or_404(Study, slug=slug)
    runs = [run for run in selectors.model_runs_for_study(study=study) if run.is_finished]
    if not request.GET:
        form = CompareForm(runs=runs)
        return render(request, "modeling/compare.html", {"study": study, "form": form})
    form = CompareForm(request.GET, runs=runs)
    if not form.is_valid():
        return render(request, "modeling/compare.html", {"study": study, "form": form}, status=400)
    run_a = selectors.model_run_get(study=study, pk=form.cleaned_data["a"])
    run_b = selectors.model_run_get(study=study, pk=form.cleaned_data["b"])
    context = comparison.compare_context(run_a, run_b) | {"study": study, "form": form}
    return render(request, "modeling/compare.html", context)


def _plan_page(request: HttpRequest, study: Study, form=None, problems=()) -> HttpResponse:
    runs = [run for run in selectors.model_runs_for_study(study=study) if run.is_finished]
    form = form or PlanForm(runs=runs)
    return render(
        request,
        "modeling/plan.html",
        {
            "study": study,
            "form": form,
            "problems": problems,
            "plans": selectors.plans_for_study(study=study),
        },
        status=400 if problems or form.errors else 200,
    )


@study_required(write=False)
@require_http_methods(["GET", "POST"])
def plan(request: HttpRequest, slug: str) -> HttpResponse:
    """List the study's plans with the form that simulates a new one (POST: make it)."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "GET":
        return _plan_page(request, study)
    runs = [run for run in selectors.model_runs_for_study(study=study) if run.is_finished]
    form = PlanForm(request.POST, runs=runs)
    if not form.is_valid():
        return _plan_page(request, study, form)
    data = dict(form.cleaned_data)
    source = data.pop("source")
    pilot = None if source == "simulator" else selectors.model_run_get(study=study, pk=int(source))
    try:
        made = plan_enqueue(study=study, run=pilot, user=request.user, **data)
    except ModelingError as error:
        return _plan_page(request, study, form, error.problems)
    return redirect(made)


def _plan(slug: str, pk: int):
    study = get_object_or_404(Study, slug=slug)
    found = selectors.plan_get(study=study, pk=pk)
    if found is None:
        raise Http404("No such plan.")
    return found


@study_required
@require_GET
def plan_detail(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Show a plan: its one-line answer, the power curve and its table (or its progress)."""
    found = _plan(slug, pk)
    if not found.is_finished:
        status = selectors.plan_status(study=found.study, pk=found.pk)
        return render(
            request,
            "modeling/plan_pending.html",
            {
                "study": found.study,
                "plan": found,
                "status": status,
                "status_url": _status_url(found),
            },
        )
    return render(
        request,
        "modeling/plan_detail.html",
        {"study": found.study, "plan": found, "result": found.result},
    )


@study_required
@require_GET
@csp_replace({"style-src": [SELF, UNSAFE_INLINE]})  # as figure: matplotlib's SVG styles inline
def plan_figure(request: HttpRequest, slug: str, pk: int, fmt: str) -> HttpResponse:
    """Return a plan's power curve as SVG, PNG or PDF."""
    found = _plan(slug, pk)
    if not found.is_finished:
        raise Http404("The plan has no power curve yet.")
    response = HttpResponse(
        figures.render_plan(found.result, fmt), content_type=figures.FORMATS[fmt]
    )
    if request.GET.get("download"):
        response["Content-Disposition"] = f'attachment; filename="{slug}-plan-{pk}-power.{fmt}"'
    response["Cache-Control"] = IMMUTABLE
    return response
