"""Builder pages of a study as a whole: new, edit its texts, duplicate, bundle import and export."""

import tempfile

from django.contrib import messages
from django.http import FileResponse, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from core.roles import researcher_required
from studies.access import study_required
from studies.builder.forms import (
    BundleUploadForm,
    MarkdownPreviewForm,
    StudyDuplicateForm,
    StudyNewForm,
    StudyTextsForm,
)
from studies.bundle_zip import study_export_zip
from studies.bundles import BundleError
from studies.import_jobs import background_import_mb, bundle_upload_submit
from studies.markdown import markdown_render
from studies.models import ImportJob, Study
from studies.study_services import TEXT_FIELDS, study_create, study_duplicate, study_texts_update


@researcher_required
@require_http_methods(["GET", "POST"])
def study_new(request: HttpRequest) -> HttpResponse:
    """Create a study (a draft) from its slug and texts."""
    form = StudyNewForm(request.POST or None)
    if request.method == "POST" and form.is_valid():
        study = study_create(**form.cleaned_data, owner=request.user)
        messages.success(request, f"Study {study.slug} created as a draft.")
        return redirect("study-page", study.slug)
    return render(request, "studies/study_new.html", {"form": form}, status=_status(form))


@study_required
@require_http_methods(["GET", "POST"])
def study_edit(request: HttpRequest, slug: str) -> HttpResponse:
    """Edit the study's title, description, consent text and guidelines."""
    study = get_object_or_404(Study, slug=slug)
    initial = {name: getattr(study, name) for name in TEXT_FIELDS}
    form = StudyTextsForm(request.POST or None, initial=initial)
    if request.method == "POST" and form.is_valid():
        changed = study_texts_update(study=study, user=request.user, **form.cleaned_data)
        messages.success(request, "Saved." if changed else "Nothing changed.")
        return redirect("study-edit", study.slug)
    return render(
        request, "studies/study_edit.html", {"study": study, "form": form}, status=_status(form)
    )


@researcher_required
@require_POST
def study_markdown_preview(request: HttpRequest) -> JsonResponse:
    """Return posted Markdown rendered exactly as the consent and guidelines pages show it."""
    form = MarkdownPreviewForm(request.POST)
    if not form.is_valid():
        return JsonResponse({"problems": form.errors.get("text", [])}, status=400)
    return JsonResponse({"html": markdown_render(form.cleaned_data["text"])})


@study_required
@require_http_methods(["GET", "POST"])
def study_duplicate_page(request: HttpRequest, slug: str) -> HttpResponse:
    """Start a new draft study from this study's material and settings, without its data."""
    study = get_object_or_404(Study, slug=slug)
    form = StudyDuplicateForm(
        request.POST or None,
        initial={"slug": f"{study.slug}-copy", "title": f"{study.title} (copy)"},
    )
    if request.method == "POST" and form.is_valid():
        copy = study_duplicate(study=study, **form.cleaned_data, owner=request.user)
        messages.success(request, f"Study {copy.slug} created from {study.slug}'s material.")
        return redirect("study-page", copy.slug)
    return render(
        request,
        "studies/study_duplicate.html",
        {"study": study, "form": form},
        status=_status(form),
    )


@researcher_required
@require_http_methods(["GET", "POST"])
def study_bundle_import(request: HttpRequest) -> HttpResponse:
    """Import a study from an uploaded bundle .zip (a large one by a worker), or list its problems."""
    form = BundleUploadForm(request.POST or None, request.FILES or None)
    problems: list[str] = []
    if request.method == "POST" and form.is_valid():
        try:
            outcome = bundle_upload_submit(
                upload=form.cleaned_data["bundle"],
                slug=form.cleaned_data["slug"],
                user=request.user,
            )
        except BundleError as error:
            problems = error.problems
        else:
            if isinstance(outcome, ImportJob):
                return redirect(outcome)
            study = outcome
            messages.success(request, f"Imported study {study.slug}: {study.title}.")
            return redirect("study-page", study.slug)
    status = 400 if problems else _status(form)
    return render(
        request,
        "studies/bundle_import.html",
        {"form": form, "problems": problems, "background_mb": background_import_mb()},
        status=status,
    )


@study_required
@require_GET
def study_bundle_export(request: HttpRequest, slug: str) -> FileResponse:
    """Download the study's bundle, as study_export writes it, as a .zip."""
    study = get_object_or_404(Study, slug=slug)
    # Spooled: a small bundle stays in memory, a large one (audio) goes to a temporary file.
    # FileResponse closes it once sent.
    stream = tempfile.SpooledTemporaryFile(max_size=16 * 1024 * 1024)  # noqa: SIM115
    study_export_zip(study=study, stream=stream)
    stream.seek(0)
    return FileResponse(
        stream,
        as_attachment=True,
        filename=f"{study.slug}-bundle.zip",
        content_type="application/zip",
    )


def _status(form) -> int:
    return 400 if form.is_bound and form.errors else 200
