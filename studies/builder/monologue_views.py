"""The builder's pages for monologues, utterances and their audio, and for distractor scenes."""

from collections.abc import Callable
from pathlib import PurePosixPath

from csp.constants import SELF
from csp.decorators import csp_update
from django.contrib import messages
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_http_methods

from studies import alignment, timing_files
from studies import distractors as distractor_services
from studies import monologues as services
from studies.access import study_required
from studies.audio import AUDIO_TYPES, MAX_AUDIO_BYTES, stored_audio_duration
from studies.images import MAX_IMAGE_BYTES
from studies.models import DistractorScene, Monologue, Recording, Study, Utterance, Word
from studies.protection import MaterialProtected

MAX_TIMING_BYTES = timing_files.MAX_TIMING_BYTES
_REFUSALS = (
    ValueError,  # also RecordingRefused and TimingRefused  # TranscriptError, AudioRefused, DistractorRefused and bad titles or texts
    MaterialProtected,
)


BULK_AUDIO_HELP = (
    "Audio per utterance: a file named m1u2 (the first monologue's second utterance, as listed "
    "below) or m1-2 (the monologue's slug, a hyphen, the utterance's number), with any suffix, "
    "goes to that utterance.",
    "One recording per monologue: a file named after a monologue's slug (m1.wav), or m2 for the "
    "second monologue listed, goes to that monologue and is aligned to its transcript.",
    "When no name fits and there are as many files as places, they go in the order of their "
    "names. A file that fits nothing is listed and not uploaded; nothing is stored before you "
    "confirm.",
)
BULK_KINDS = [
    {"value": "utterance", "label": "audio, one file per utterance", "max_bytes": MAX_AUDIO_BYTES},
    {
        "value": "monologue",
        "label": "one recording per monologue",
        "max_bytes": alignment.MAX_RECORDING_BYTES,
    },
]
BULK_PICTURES_HELP = (
    "Every picture becomes a distractor scene, labelled with its file name, in the order of the "
    "names; nothing is stored before you confirm.",
)


class _BadRequest(Exception):
    """The request lacks a field or names a row of another study."""


def _wants_json(request: HttpRequest) -> bool:
    return "application/json" in request.headers.get("Accept", "")


def _position(request: HttpRequest) -> int:
    try:
        return int(request.POST.get("position", ""))
    except ValueError:
        raise _BadRequest("position must be a whole number") from None


def _upload(request: HttpRequest, key: str, limit: int) -> tuple[bytes, str]:
    upload = request.FILES.get(key)
    if upload is None:
        raise ValueError("Choose a file to upload.")
    if upload.size > limit:
        raise ValueError(f"{upload.name}: the file is larger than {limit // 2**20} MB")
    return upload.read(), upload.name


def _monologue(study: Study, request: HttpRequest) -> Monologue:
    return get_object_or_404(Monologue, study=study, pk=request.POST.get("monologue") or 0)


def _utterance(study: Study, request: HttpRequest) -> Utterance:
    return get_object_or_404(
        Utterance.objects.select_related("monologue"),
        monologue__study=study,
        pk=request.POST.get("utterance") or 0,
    )


def _transcript(study, request, user):
    created = services.monologues_from_transcript(
        study=study, text=request.POST.get("transcript", ""), user=user
    )
    n = sum(m.utterances.count() for m in created)
    return {}, f"Added {len(created)} monologue(s) with {n} utterance(s)."


def _monologue_add(study, request, user):
    monologue = services.monologue_create(
        study=study, title=request.POST.get("title", ""), user=user
    )
    return {"monologue": monologue.pk}, f"Added {monologue.title!r}."


def _monologue_edit(study, request, user):
    monologue = services.monologue_update(
        monologue=_monologue(study, request), title=request.POST.get("title", ""), user=user
    )
    return {}, f"Renamed to {monologue.title!r}."


def _monologue_delete(study, request, user):
    monologue = _monologue(study, request)
    services.monologue_delete(monologue=monologue, user=user)
    return {}, f"Deleted {monologue.title!r}."


def _monologue_move(study, request, user):
    order = services.monologue_move(
        monologue=_monologue(study, request), position=_position(request), user=user
    )
    return {"order": order}, "Monologues reordered."


def _utterance_add(study, request, user):
    utterance = services.utterance_create(
        monologue=_monologue(study, request), text=request.POST.get("text", ""), user=user
    )
    return {"utterance": utterance.pk}, f"Added utterance {utterance.order}."


def _utterance_edit(study, request, user):
    services.utterance_update(
        utterance=_utterance(study, request), text=request.POST.get("text", ""), user=user
    )
    return {}, "Utterance saved."


def _utterance_delete(study, request, user):
    services.utterance_delete(utterance=_utterance(study, request), user=user)
    return {}, "Utterance deleted."


def _utterance_move(study, request, user):
    order = services.utterance_move(
        utterance=_utterance(study, request), position=_position(request), user=user
    )
    return {"order": order}, "Utterances reordered."


def _audio_upload(study, request, user):
    utterance = _utterance(study, request)
    data, name = _upload(request, "audio", MAX_AUDIO_BYTES)
    seconds = services.utterance_audio_set(utterance=utterance, data=data, name=name, user=user)
    rendition = " (with a rendition for Safari and iOS)" if utterance.audio_universal else ""
    return (
        {"seconds": round(seconds, 3), "url": utterance.audio.url},
        f"Audio of utterance {utterance.order} saved: {seconds:.2f} s{rendition}.",
    )


def _recording_upload(study, request, user):
    monologue = _monologue(study, request)
    upload = request.FILES.get("recording")
    if upload is None:
        raise ValueError("Choose a recording to upload.")
    recording = alignment.recording_set(monologue=monologue, upload=upload, user=user)
    recording.refresh_from_db()
    return (
        {"recording": recording.pk, "status": recording.status},
        f"Recording of {monologue.title} saved ({recording.duration_seconds:.1f} s): "
        f"{_alignment_said(recording)}",
    )


def _alignment_said(recording) -> str:
    if recording.is_pending:
        return "its alignment is queued."
    if recording.status == recording.Status.FAILED:
        return f"it could not be aligned: {recording.error}"
    problems = len(recording.problems)
    return "aligned." if not problems else f"aligned, with {problems} problem(s) to check."


def _recording_align(study, request, user):
    monologue = _monologue(study, request)
    recording = get_object_or_404(Recording, monologue=monologue)
    recording = alignment.recording_align_queue(recording=recording, user=user)
    return {"status": recording.status}, f"{monologue.title}: {_alignment_said(recording)}"


def _recording_remove(study, request, user):
    monologue = _monologue(study, request)
    alignment.recording_remove(monologue=monologue, user=user)
    return {}, f"Removed the recording of {monologue.title}."


def _timing_import(study, request, user):
    monologue = _monologue(study, request)
    data, name = _upload(request, "timing", MAX_TIMING_BYTES)
    alignment.timing_import(monologue=monologue, data=data, name=name, user=user)
    return {}, f"Imported the timing of {monologue.title} from {name}."


def _audio_remove(study, request, user):
    services.utterance_audio_remove(utterance=_utterance(study, request), user=user)
    return {}, "Audio removed."


_ACTIONS: dict[str, Callable] = {
    "transcript": _transcript,
    "monologue-add": _monologue_add,
    "monologue-edit": _monologue_edit,
    "monologue-delete": _monologue_delete,
    "monologue-move": _monologue_move,
    "utterance-add": _utterance_add,
    "utterance-edit": _utterance_edit,
    "utterance-delete": _utterance_delete,
    "utterance-move": _utterance_move,
    "audio-upload": _audio_upload,
    "audio-remove": _audio_remove,
    "recording-upload": _recording_upload,
    "recording-align": _recording_align,
    "recording-remove": _recording_remove,
    "timing-import": _timing_import,
}


def _refusal_text(error: Exception) -> str:
    problems = getattr(error, "problems", None)
    return "\n".join(problems) if problems else str(error)


def _run(request: HttpRequest, study: Study, actions: dict[str, Callable], page: str):
    """Run the posted action; answer JSON to scripts, else redirect back with a message."""
    action = actions.get(request.POST.get("action", ""))
    try:
        if action is None:
            raise _BadRequest("unknown action")
        data, message = action(study, request, request.user)
    except _BadRequest as error:
        if _wants_json(request):
            return JsonResponse({"error": str(error)}, status=400)
        return HttpResponse(str(error), status=400, content_type="text/plain")
    except _REFUSALS as error:
        status = 409 if isinstance(error, MaterialProtected) else 400
        if _wants_json(request):
            return JsonResponse(
                {"error": _refusal_text(error), "problems": getattr(error, "problems", [])},
                status=status,
            )
        for line in _refusal_text(error).split("\n"):
            messages.error(request, line)
        return redirect(page, study.slug)
    if _wants_json(request):
        return JsonResponse({"ok": True, "message": message, **data})
    messages.success(request, message)
    return redirect(page, study.slug)


def monologue_rows(study: Study) -> list[dict]:
    """Return the study's monologues, each with its utterances, their audio and duration."""
    rows = []
    for monologue in study.monologues.order_by("order").prefetch_related("utterances"):
        utterances = []
        for utterance in sorted(monologue.utterances.all(), key=lambda u: u.order):
            seconds = stored_audio_duration(utterance.audio)
            utterances.append(
                {
                    "utterance": utterance,
                    "seconds": seconds,
                    "audio_type": _media_type(utterance.audio.name) if utterance.audio else "",
                    "unreadable": bool(utterance.audio) and seconds is None,
                }
            )
        recording = Recording.objects.filter(monologue=monologue).first()
        words = Word.objects.filter(utterance__monologue=monologue)
        rows.append(
            {
                "monologue": monologue,
                "utterances": utterances,
                "seconds": recording.duration_seconds
                if recording
                else sum(u["seconds"] or 0 for u in utterances),
                "recording": recording,
                "words": words.count(),
                "timed": words.filter(start_seconds__isnull=False).count(),
            }
        )
    return rows


def _media_type(name: str) -> str:
    return AUDIO_TYPES.get(PurePosixPath(name).suffix.lower(), "")


@study_required
@require_http_methods(["GET", "POST"])
# blob: lets the page play back a recording made in the browser before it is kept.
@csp_update({"media-src": [SELF, "blob:"]})
def monologues(request: HttpRequest, slug: str) -> HttpResponse:
    """Paste a transcript, edit, reorder and delete monologues and utterances, set their audio."""
    study = get_object_or_404(Study, slug=slug)
    preview = None
    problems: list[str] = []
    transcript = ""
    if request.method == "POST" and request.POST.get("action") == "transcript-preview":
        transcript = request.POST.get("transcript", "")
        try:
            preview = services.transcript_parse(transcript)
        except services.TranscriptError as error:
            problems = error.problems
    elif request.method == "POST":
        return _run(request, study, _ACTIONS, "study-monologues")
    return render(
        request,
        "studies/monologues.html",
        {
            "study": study,
            "rows": monologue_rows(study),
            "preview": preview,
            "problems": problems,
            "transcript": transcript,
            "max_chars": services.MAX_UTTERANCE_CHARS,
            "max_audio_mb": MAX_AUDIO_BYTES // 2**20,
            "max_audio_bytes": MAX_AUDIO_BYTES,
            "bulk_help": BULK_AUDIO_HELP,
            "bulk_kinds": BULK_KINDS,
            "max_recording_mb": alignment.MAX_RECORDING_BYTES // 2**20,
        },
    )


def _distractor_add(study, request, user):
    data, name = _upload(request, "image", MAX_IMAGE_BYTES)
    distractor = distractor_services.distractor_create(
        study=study, data=data, name=name, label=request.POST.get("label", ""), user=user
    )
    return (
        {"distractor": distractor.pk, "url": distractor.image.url, "label": distractor.label},
        f"Added distractor scene {distractor.label!r}.",
    )


def _distractor_remove(study, request, user):
    distractor = get_object_or_404(
        DistractorScene, study=study, pk=request.POST.get("distractor") or 0
    )
    distractor_services.distractor_delete(distractor=distractor, user=user)
    return {}, f"Removed distractor scene {distractor.label!r}."


@study_required
@require_http_methods(["GET", "POST"])
def distractors(request: HttpRequest, slug: str) -> HttpResponse:
    """Upload, preview and remove the pictures the attention check shows beside the scene."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "POST":
        actions = {"distractor-add": _distractor_add, "distractor-remove": _distractor_remove}
        return _run(request, study, actions, "study-distractors")
    return render(
        request,
        "studies/distractors.html",
        {
            "study": study,
            "distractors": list(study.distractors.order_by("order")),
            "max_image_mb": MAX_IMAGE_BYTES // 2**20,
            "max_image_bytes": MAX_IMAGE_BYTES,
            "bulk_help": BULK_PICTURES_HELP,
        },
    )


@study_required
@require_http_methods(["GET"])
def monologue_timing(request: HttpRequest, slug: str, pk: int, kind: str) -> HttpResponse:
    """Download a monologue's timing as a Praat TextGrid or an ELAN .eaf file."""
    study = get_object_or_404(Study, slug=slug)
    monologue = get_object_or_404(Monologue, study=study, pk=pk)
    if kind not in timing_files.FORMATS:
        raise Http404("no such timing format")
    try:
        data, name = alignment.timing_export(monologue=monologue, kind=kind)
    except ValueError as error:
        return HttpResponse(str(error), status=404, content_type="text/plain")
    response = HttpResponse(data, content_type=timing_files.CONTENT_TYPES[kind])
    response["Content-Disposition"] = f'attachment; filename="{name}"'
    return response


@study_required
@require_http_methods(["GET"])
def monologue_alignment(request: HttpRequest, slug: str, pk: int) -> JsonResponse:
    """Return the alignment's state and progress as JSON, for the page to follow it."""
    recording = get_object_or_404(
        Recording.objects.select_related("monologue__study"), monologue__study__slug=slug,
        monologue__pk=pk,
    )  # fmt: skip
    return JsonResponse(
        alignment.recording_status(recording=recording), headers={"Cache-Control": "no-store"}
    )
