"""The page and status endpoint of an import a worker does: its progress, problems or result."""

from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import render
from django.urls import reverse
from django.views.decorators.http import require_GET

from core.roles import researcher_required
from studies.access import import_jobs_for
from studies.import_jobs import import_job_status


@researcher_required
@require_GET
def import_job_page(request: HttpRequest, pk: int) -> HttpResponse:
    """Show an import's progress while it is queued or running, then its result or problems."""
    job = import_jobs_for(request.user).select_related("study", "created_by").filter(pk=pk).first()
    if job is None:
        raise Http404("No such import.")
    return render(
        request,
        "studies/import_job.html",
        {
            "job": job,
            "status": import_job_status(pk=pk),
            "status_url": reverse("import-job-status", args=[pk]),
        },
    )


@researcher_required
@require_GET
def import_job_status_json(request: HttpRequest, pk: int) -> JsonResponse:
    """Return an import's state and progress as JSON, for its page to follow without reloading."""
    status = (
        import_job_status(pk=pk) if import_jobs_for(request.user).filter(pk=pk).exists() else None
    )
    if status is None:
        return JsonResponse({"detail": "No such import."}, status=404)
    return JsonResponse(status, headers={"Cache-Control": "no-store"})
