"""The researcher's cue settings: which layers annotators do, who marks cues, the kinds."""

from django.contrib import messages
from django.core.exceptions import ValidationError
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect
from django.views.decorators.http import require_POST

from annotator import cues
from annotator.cue_forms import CueKindForm, CueKindRemoveForm, CueLayersForm
from annotator.views import form_errors
from studies.access import study_required
from studies.models import Study


def _saved_or_refused(request: HttpRequest, study: Study, action, success: str) -> HttpResponse:
    """Run the service action, say what happened, and go back to the set-up page."""
    try:
        action()
    except ValidationError as error:
        messages.error(request, " ".join(error.messages))
    else:
        messages.success(request, success)
    return redirect("annotator:manage", study.slug)


@require_POST
@study_required
def layers_save(request: HttpRequest, slug: str) -> HttpResponse:
    """Store which layers the study's annotators do and who marks cues."""
    study = get_object_or_404(Study, slug=slug)
    form = CueLayersForm(request.POST)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return redirect("annotator:manage", study.slug)
    values = form.cleaned_data
    return _saved_or_refused(
        request,
        study,
        lambda: cues.cue_layers_update(
            study=study,
            layers=values["layers"],
            cue_annotators_mode=values["cue_annotators_mode"],
            cue_annotator_ids=[user.id for user in values["cue_annotators"]],
        ),
        "Annotation layers saved.",
    )


@require_POST
@study_required
def kind_add(request: HttpRequest, slug: str) -> HttpResponse:
    """Add a kind of cue to the study."""
    study = get_object_or_404(Study, slug=slug)
    form = CueKindForm(request.POST)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return redirect("annotator:manage", study.slug)
    values = form.cleaned_data
    return _saved_or_refused(
        request,
        study,
        lambda: cues.cue_kind_add(study=study, name=values["name"], counts_as=values["counts_as"]),
        "Cue kind added.",
    )


@require_POST
@study_required
def kind_remove(request: HttpRequest, slug: str) -> HttpResponse:
    """Remove a kind of cue the study added and no cue has."""
    study = get_object_or_404(Study, slug=slug)
    form = CueKindRemoveForm(request.POST, study=study)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return redirect("annotator:manage", study.slug)
    kind = form.cleaned_data["kind"]
    return _saved_or_refused(
        request,
        study,
        lambda: cues.cue_kind_remove(study=study, kind=kind),
        f"Cue kind “{kind.name}” removed.",
    )
