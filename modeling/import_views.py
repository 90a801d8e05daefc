"""Researchers' pages importing a linguistic.csv and responses.csv, into a study or as a new one."""

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_http_methods

from core.roles import researcher_required
from modeling.import_forms import EngineDataNewStudyForm, EngineDataUploadForm
from modeling.import_jobs import engine_upload_submit
from modeling.services.errors import ModelingError
from studies.access import study_required
from studies.import_jobs import background_import_mb
from studies.models import ImportJob, Study


def _posted(request: HttpRequest) -> tuple:
    """Return a form's data and files: a post without any is still a post, and bound."""
    return (request.POST, request.FILES) if request.method == "POST" else (None, None)


def _import(
    request: HttpRequest, form: EngineDataUploadForm, *, study: Study | None
) -> HttpResponse:
    """Answer the import page's request: the form again, the problems, or where the import went."""
    problems: list[str] = []
    if request.method == "POST" and form.is_valid():
        create = study is None
        try:
            outcome = engine_upload_submit(
                linguistic=form.cleaned_data["linguistic"],
                responses=form.cleaned_data["responses"],
                slug=form.cleaned_data["slug"] if create else study.slug,
                create=create,
                user=request.user,
            )
        except ModelingError as error:
            problems = error.problems
        else:
            if isinstance(outcome, ImportJob):
                return redirect(outcome)
            imported, n_statuses, n_participants = outcome
            messages.success(
                request,
                f"{'Created' if create else 'Imported into'} study {imported.slug}: "
                f"{n_statuses} linguistic statuses, {n_participants} imported participants.",
            )
            return redirect("modeling:study", imported.slug)
    failed = bool(problems) or (form.is_bound and bool(form.errors))
    return render(
        request,
        "modeling/import.html",
        {
            "form": form,
            "study": study,
            "problems": problems,
            "background_mb": background_import_mb(),
        },
        status=400 if failed else 200,
    )


@study_required
@require_http_methods(["GET", "POST"])
def data_import(request: HttpRequest, slug: str) -> HttpResponse:
    """Import a linguistic.csv and responses.csv into the study, as import_engine_data does."""
    study = get_object_or_404(Study, slug=slug)
    return _import(request, EngineDataUploadForm(*_posted(request)), study=study)


@researcher_required
@require_http_methods(["GET", "POST"])
def data_study_new(request: HttpRequest) -> HttpResponse:
    """Create a study from a linguistic.csv and responses.csv, as import_engine_data --create does."""
    return _import(request, EngineDataNewStudyForm(*_posted(request)), study=None)
