"""The study's own page: its readiness, its life cycle and the way to every part of the builder."""

from collections.abc import Callable

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_GET, require_POST

from studies.access import study_required
from studies.lifecycle import LifecycleRefused, study_close, study_launch, study_reopen
from studies.models import Study
from studies.readiness import ERROR, study_readiness
from studies.selectors import study_changes


def _hub(
    request: HttpRequest, study: Study, *, refusal: list[str] | None = None, status: int = 200
) -> HttpResponse:
    # Recomputed on every visit: the material may have changed in any other page or the admin.
    findings = study_readiness(study=study)
    errors = [f for f in findings if f.level == ERROR]
    return render(
        request,
        "studies/study.html",
        {
            "study": study,
            "errors": errors,
            "warnings": [f for f in findings if f.level != ERROR],
            "changes": study_changes(study=study),
            "refusal": refusal or [],
            # An analyst reads the page; the buttons that change the study are not theirs.
            "may_write": request.study_access.may_write,
        },
        status=status,
    )


@study_required
@require_GET
def study_page(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's status, readiness check, recent changes and links to every part."""
    return _hub(request, get_object_or_404(Study, slug=slug))


def _transition(service: Callable[..., Study], done: str):
    @study_required
    @require_POST
    def view(request: HttpRequest, slug: str) -> HttpResponse:
        study = get_object_or_404(Study, slug=slug)
        try:
            service(study=study, user=request.user)
        except LifecycleRefused as refused:
            return _hub(request, study, refusal=refused.problems, status=400)
        messages.success(request, done)
        return redirect("study-page", study.slug)

    view.__doc__ = service.__doc__
    view.__name__ = service.__name__
    return view


launch = _transition(study_launch, "The study is live: participants can take part now.")
close = _transition(
    study_close,
    "The study is closed: no one new can enter; whoever had started may finish.",
)
reopen = _transition(study_reopen, "The study is live again: participants can take part.")
