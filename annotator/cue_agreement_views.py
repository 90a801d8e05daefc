"""The agreement page's cue section: deciding the cue status of a step x object."""

from django.contrib import messages
from django.core.exceptions import ValidationError
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404
from django.views.decorators.http import require_POST

from annotator.cue_adjudications import cue_adjudication_set
from annotator.forms import CueAdjudicationForm
from annotator.views import _back_to_agreement, form_errors
from studies.access import study_required
from studies.models import Study


@require_POST
@study_required
def cue_adjudicate(request: HttpRequest, slug: str) -> HttpResponse:
    """Record the decided cue status of one step x object."""
    study = get_object_or_404(Study, slug=slug)
    form = CueAdjudicationForm(request.POST, study=study)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return _back_to_agreement(request, study, anchor="cue-agreement")
    try:
        cue_adjudication_set(
            monologue=form.cleaned_data["monologue_obj"],
            step=form.cleaned_data["step"],
            scene_object=form.cleaned_data["object_obj"],
            status=form.cleaned_data["status"],
            user=request.user,
        )
    except ValidationError as error:
        messages.error(request, " ".join(error.messages))
    return _back_to_agreement(request, study, anchor="cue-agreement")
