"""The builder's timing view of a monologue: its recording's waveform, boundaries to correct."""

from django.http import HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, render
from django.views.decorators.http import require_GET, require_POST

from studies.access import study_required
from studies.boundaries import BoundaryRefused, word_boundary_set
from studies.media import MediaError
from studies.models import Monologue, Recording, Study, Word
from studies.protection import MaterialProtected
from studies.selectors import monologue_timing
from studies.waveform import recording_waveform


def _monologue(slug: str, monologue: str) -> tuple[Study, Monologue]:
    study = get_object_or_404(Study, slug=slug)
    return study, get_object_or_404(Monologue, study=study, slug=monologue)


@study_required
@require_GET
def monologue_page(request: HttpRequest, slug: str, monologue: str) -> HttpResponse:
    """Show the monologue's words lighting up as they play, and its waveform to correct them."""
    study, found = _monologue(slug, monologue)
    timing = monologue_timing(monologue=found)
    return render(
        request,
        "studies/monologue.html",
        {
            "study": study,
            "monologue": found,
            "timing": timing,
            "has_recording": Recording.objects.filter(monologue=found).exists(),
            "read_only": not request.study_access.may_write,
        },
    )


@study_required
@require_GET
def monologue_waveform(request: HttpRequest, slug: str, monologue: str) -> JsonResponse:
    """Answer the peaks of the monologue's recording, to draw its waveform."""
    _, found = _monologue(slug, monologue)
    recording = get_object_or_404(Recording, monologue=found)
    try:
        return JsonResponse(recording_waveform(recording=recording))
    except (MediaError, OSError) as error:
        return JsonResponse({"error": f"The recording cannot be read: {error}"}, status=409)


@study_required
@require_POST
def monologue_boundary(request: HttpRequest, slug: str, monologue: str) -> JsonResponse:
    """Move one word's start or end (an utterance's: its first or last word's) and save it."""
    _, found = _monologue(slug, monologue)
    word = get_object_or_404(
        Word.objects.select_related("utterance__monologue"),
        utterance__monologue=found,
        pk=request.POST.get("word") if request.POST.get("word", "").isdigit() else 0,
    )
    edge = request.POST.get("edge", "")
    try:
        word = word_boundary_set(
            word=word, edge=edge, seconds=request.POST.get("seconds"), user=request.user
        )
    except BoundaryRefused as error:
        return JsonResponse({"error": str(error)}, status=400)
    except MaterialProtected as error:
        return JsonResponse({"error": "\n".join(error.problems)}, status=409)
    utterance = word.utterance
    return JsonResponse(
        {
            "ok": True,
            "message": f"Saved: the {edge} of “{word.text}” at {getattr(word, f'{edge}_seconds'):.3f} s.",
            "word": {
                "id": word.pk,
                "start": word.start_seconds,
                "end": word.end_seconds,
                "startCorrected": word.start_corrected,
                "endCorrected": word.end_corrected,
            },
            "utterance": {
                "id": utterance.pk,
                "start": utterance.start_seconds,
                "end": utterance.end_seconds,
            },
        }
    )
