"""The Prolific pages: the study's Prolific dashboard, its token, its set-up and its work."""

from decimal import Decimal

from django.contrib import messages
from django.http import Http404, HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_POST

from studies.access import study_required
from studies.models import Study
from survey.prolific.forms import ProlificSetupForm, ProlificTokenForm
from survey.prolific.models import ProlificTask
from survey.prolific.selectors import prolific_dashboard
from survey.prolific.setup import (
    TOKEN_MAX,
    ProlificSetupError,
    prolific_setup_update,
    prolific_token_remove,
    prolific_token_store,
)
from survey.prolific.tasks import prolific_task_queue

# What Prolific puts in the participants' link (its own placeholders, kept literally).
PROLIFIC_PARAMETERS = (
    "?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}"
)


def _amount(minor: int) -> Decimal:
    """Return an amount in pence or cents as pounds or dollars with two decimals."""
    return (Decimal(minor) / 100).quantize(Decimal("0.01"))


def _setup_initial(link) -> dict:
    return {
        "name": link.name,
        "description": link.description,
        "estimated_minutes": link.estimated_minutes,
        "reward": _amount(link.reward_minor) if link.reward_minor else None,
        "bonus": _amount(link.bonus_minor),
        "excluded_action": link.excluded_action,
        "technical_action": link.technical_action,
    }


def _page(request: HttpRequest, study: Study, form=None, status: int = 200) -> HttpResponse:
    data = prolific_dashboard(study=study)
    template = "survey/prolific.html"
    if request.GET.get("fragment"):
        template = "survey/_prolific_status.html"
    form = form or ProlificSetupForm(initial=_setup_initial(data["link"]))
    context = {"study": study, "data": data, "form": form, "kinds": ProlificTask.Kind}
    return render(request, template, context, status=status)


@study_required
@require_GET
def prolific_page(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's Prolific study: state, places, submissions, what the app did."""
    return _page(request, get_object_or_404(Study, slug=slug))


@study_required(write=True)
@require_POST
def prolific_token(request: HttpRequest, slug: str) -> HttpResponse:
    """Store a pasted Prolific API token (replacing any), or remove it."""
    study = get_object_or_404(Study, slug=slug)
    try:
        if request.POST.get("remove"):
            prolific_token_remove(study=study, user=request.user)
            messages.success(
                request, "The Prolific token is removed; the app no longer calls Prolific."
            )
        else:
            form = ProlificTokenForm(request.POST)
            if not form.is_valid():
                raise ProlificSetupError(
                    "Paste the API token from Prolific (Settings, API tokens), at most "
                    f"{TOKEN_MAX} characters."
                )
            prolific_token_store(study=study, token=form.cleaned_data["token"], user=request.user)
            messages.success(
                request, "The Prolific token is stored encrypted; it is not shown again."
            )
    except ProlificSetupError as error:
        messages.error(request, " ".join(error.messages))
    return redirect("survey:settings", study.slug)


@study_required(write=True)
@require_POST
def prolific_setup(request: HttpRequest, slug: str) -> HttpResponse:
    """Store what the Prolific study asks and pays and how excluded ones are reviewed."""
    study = get_object_or_404(Study, slug=slug)
    form = ProlificSetupForm(request.POST)
    if form.is_valid():
        try:
            prolific_setup_update(study=study, user=request.user, **form.cleaned_data)
        except ProlificSetupError as error:
            for field, problems in error.message_dict.items():
                form.add_error(field if field in form.fields else None, problems)
        else:
            messages.success(request, "Recruitment settings saved.")
            return redirect("survey:prolific", study.slug)
    return _page(request, study, form=form, status=400)


@study_required(write=True)
@require_POST
def prolific_work(request: HttpRequest, slug: str, kind: str) -> HttpResponse:
    """Queue work on Prolific (create the draft, publish it, review submissions) for a worker."""
    study = get_object_or_404(Study, slug=slug)
    if kind not in ProlificTask.Kind.values:
        raise Http404("No such work on Prolific.")
    study_url = request.build_absolute_uri(reverse("survey:entry", args=[study.slug]))
    try:
        task = prolific_task_queue(
            study=study, kind=kind, user=request.user, study_url=study_url + PROLIFIC_PARAMETERS
        )
    except ProlificSetupError as error:
        messages.error(request, " ".join(error.messages))
    else:
        if task.status == task.Status.FAILED:
            messages.error(request, task.error)
        elif task.status == task.Status.FINISHED:
            messages.success(request, f"{task.get_kind_display()}: done.")
        else:
            messages.success(request, f"{task.get_kind_display()}: queued for the worker.")
    return redirect("survey:prolific", study.slug)
