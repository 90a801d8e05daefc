"""Participant pages of the study's steps, from the sound check to the end, and their files."""

import contextlib
import random
from collections.abc import Collection
from pathlib import Path, PurePosixPath

from django.http import (
    FileResponse,
    HttpRequest,
    HttpResponse,
    HttpResponseRedirect,
    JsonResponse,
)
from django.shortcuts import redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from core.bodies import BodyError
from studies.audio import AUDIO_TYPES, audio_sources
from studies.media import MediaError
from studies.prefixes import RENDITION_TYPES
from studies.steps import monologue_steps
from studies.views import MEDIA_POLICY, stored_file, study_medium
from survey.audio import AUDIO_CHECK_WORDS, audio_check_files
from survey.errors import StepError
from survey.forms import (
    AnswerForm,
    AttentionForm,
    AudioCheckForm,
    DemographicsForm,
    RatingForm,
    TechnicalProblemForm,
    events_posted,
)
from survey.framing import participant_page
from survey.models import (
    RATING_MAX,
    RATING_MIN,
    Participant,
    Question,
    State,
)
from survey.presenters import object_drawings
from survey.rating_selectors import (
    current_point,
    participant_offer,
)
from survey.selectors.participants import participant_seed
from survey.selectors.settings import survey_settings_for
from survey.selectors.steps import (
    attention_options,
    current_choice,
    listening,
    plays_utterance_files,
    question_sequence,
)
from survey.services.answers import answer_record
from survey.services.cells import cell_rendition_ensure
from survey.services.events import MAX_EVENTS_BODY_BYTES, events_record
from survey.services.participants import (
    AUDIO_STEPS,
    MAX_AUDIO_CHECK_ATTEMPTS,
    participant_attention,
    participant_audio_check,
    participant_demographics,
    participant_listened,
    participant_memorised,
    participant_technical_problem,
)
from survey.services.ratings import rating_record, rating_skip
from survey.signatures import token_sign
from survey.views.participation import (
    _end_context,
    current_question,
    not_served,
    opaque_name,
    opaque_pick,
    participant_step,
    participation_file,
    private_file,
    progress_of,
    prolific_url,
    step_error,
    step_url,
    token_participant,
    withdrawal_url,
)

# How long the player waits for a recording that buffers or stalls before calling it a failure.
AUDIO_STALL_SECONDS = 15


QUESTION_TEXT = {
    Question.Q1: "it",
    Question.Q2: "that",
}


def _scene_context(
    participant: Participant, *, chosen: Collection[str] = (), objects: list | None = None
) -> dict:
    """Return what every page that draws the scene shows: the study, its scene and objects.

    objects are the study's scene objects in order, when the caller has read them already.
    """
    study = participant.study
    scene = study.scene
    objects = object_drawings(
        list(study.scene_objects.order_by("order")) if objects is None else objects,
        width=scene.width,
        height=scene.height,
        chosen=chosen,
    )
    return {
        "participant": participant,
        "study": study,
        "scene": scene,
        # Through the participation, so that no page names the file the attention check asks for.
        "scene_url": reverse("survey:scene-picture", args=[study.slug, token_sign(participant)]),
        "objects": objects,
        "progress": progress_of(participant),
    }


@require_http_methods(["GET", "POST"])
@participant_step(State.AUDIO_CHECK)
def audio_check(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Play a short spoken word and let the participant pick it among four."""
    wrong = False
    if request.method == "POST":
        word = AudioCheckForm.posted(request.POST)["word"]
        if participant_audio_check(participant=participant, word=word):
            return redirect(step_url(participant))
        wrong = True
    words = list(AUDIO_CHECK_WORDS)
    random.Random(participant_seed(participant, "audio-check-order")).shuffle(words)
    args = [participant.study.slug, token_sign(participant)]
    # Fetched through the participation: neither the page nor the URL names the word.
    sources = [
        {
            "url": reverse("survey:audio-check-word", args=[*args, opaque_name(i, path.name)]),
            "type": AUDIO_TYPES[path.suffix],
        }
        for i, path in enumerate(audio_check_files(participant.audio_check_word))
    ]
    return render(
        request,
        "survey/audio_check.html",
        {
            "participant": participant,
            "study": participant.study,
            "words": words,
            "sources": sources,
            "wrong": wrong,
            # No guess is taken any more: what is left is the way out.
            "exhausted": participant.audio_check_attempts >= MAX_AUDIO_CHECK_ATTEMPTS,
            "problem_url": reverse("survey:technical-problem", args=args),
            "stall_seconds": AUDIO_STALL_SECONDS,
            "progress": progress_of(participant),
        },
        status=200,
    )


@participation_file(State.AUDIO_CHECK, over="The sound check is over.")
def audio_check_word(request: HttpRequest, participant: Participant, name: str) -> HttpResponse:
    """Serve a recording of the participant's sound-check word while the sound check is on."""
    paths = audio_check_files(participant.audio_check_word)
    index = opaque_pick(name, [path.name for path in paths])
    if index is None:
        return not_served("No such recording.", 404)
    path: Path = paths[index]
    response = FileResponse(path.open("rb"), content_type=AUDIO_TYPES[path.suffix])
    response["X-Content-Type-Options"] = "nosniff"
    response["Content-Security-Policy"] = MEDIA_POLICY
    return private_file(response)


@require_http_methods(["GET", "POST"])
@participant_step(State.MEMORISE)
def memorise(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Show the scene with its labels; Continue after the study's minimum time."""
    if request.method == "POST":
        participant_memorised(participant=participant)
        return redirect(step_url(participant))
    settings = survey_settings_for(study=participant.study)
    return render(
        request,
        "survey/memorise.html",
        {**_scene_context(participant), "seconds": settings.memorise_seconds},
    )


@require_http_methods(["GET", "POST"])
@participant_step(State.LISTEN)
def listen(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Play the cell's prefix of the monologue; Continue after the last utterance ended."""
    if request.method == "POST":
        participant_listened(participant=participant)
        return redirect(step_url(participant))
    heard = listening(participant=participant)
    args = [participant.study.slug, token_sign(participant)]
    cell = participant.cell
    # The monologue's steps, read once: the rendition's check and the files' both need them.
    steps = monologue_steps(monologue=cell.monologue)
    # Without a file to play, the page's failure exit ends the participation, uncounted.
    with contextlib.suppress(MediaError):
        cell = cell_rendition_ensure(cell=cell, steps=steps)
    # The page offers what the replay policy still allows: a reload resumes a run cut short
    # (at heard.resume_at), and a recording heard as often as allowed is not handed over again.
    audio = []
    if cell.media and heard.may_play:
        # One file, cut to end with the prefix: it plays as the prefix's last part.
        url = _listen_audio_url(args, cell.prefix, 0, cell.media.name)
        kind = RENDITION_TYPES.get(PurePosixPath(cell.media.name).suffix, "")
        audio.append(
            {"utterance": cell.prefix, "url": url, "sources": [{"url": url, "type": kind}]}
        )
    elif heard.may_play and plays_utterance_files(cell, steps):
        for u in cell.monologue.utterances.filter(order__lte=cell.prefix).order_by("order"):
            # With a rendition the browser picks what it plays (Safari skips Ogg for the AAC).
            # Each source is fetched through the participation, which refuses a replay.
            sources = [
                {**source, "url": _listen_audio_url(args, u.order, i, source["url"])}
                for i, source in enumerate(audio_sources(u.audio, u.audio_universal))
            ]
            audio.append(
                {
                    "utterance": u.order,
                    "url": sources[0]["url"] if sources else "",
                    "sources": sources,
                }
            )
    return render(
        request,
        "survey/listen.html",
        {
            **_scene_context(participant),
            "audio": audio,
            "heard": heard,
            "prefix": cell.prefix,
            # A cut prefix is one part; utterance files are one part each.
            "parts": 1 if cell.media else cell.prefix,
            "stall_seconds": AUDIO_STALL_SECONDS,
            "events_url": reverse("survey:events", args=args),
            "problem_url": reverse("survey:technical-problem", args=args),
        },
    )


def _listen_audio_url(args: list, utterance: int, index: int, stored_url: str) -> str:
    """Return the participation's URL of one source of an utterance, named by its suffix."""
    return reverse("survey:listen-audio", args=[*args, utterance, opaque_name(index, stored_url)])


@participation_file(State.LISTEN, over="The listening step is over.")
def listen_audio(
    request: HttpRequest, participant: Participant, utterance: int, name: str
) -> HttpResponse:
    """Serve a recording of the participant's prefix while the replay policy allows a play."""
    if not listening(participant=participant).may_play:
        return not_served("The recording was heard as often as the study allows.", 403)
    cell = participant.cell
    if cell.media:
        # The prefix's own rendition is the only file of such a cell, never the recording.
        if utterance != cell.prefix or opaque_pick(name, [cell.media.name]) is None:
            return not_served("No such recording.", 404)
        suffix = PurePosixPath(cell.media.name).suffix
        return private_file(
            stored_file(cell.media.name, RENDITION_TYPES.get(suffix), request.headers.get("Range"))
        )
    if not plays_utterance_files(cell):
        # An utterance file would say more than a prefix that ends inside it.
        return not_served("No such recording.", 404)
    found = participant.cell.monologue.utterances.filter(
        order=utterance, order__lte=participant.cell.prefix
    ).first()
    files = [f for f in (found.audio, found.audio_universal) if f] if found else []
    index = opaque_pick(name, [f.name for f in files])
    if index is None:
        return not_served("No such recording.", 404)
    return private_file(study_medium(files[index].name, range_header=request.headers.get("Range")))


@require_POST
@participant_step(*AUDIO_STEPS)
def technical_problem(request: HttpRequest, participant: Participant) -> HttpResponse:
    """End the participation when its audio cannot be played; Prolific gets its code."""
    posted = TechnicalProblemForm.posted(request.POST)
    participant_technical_problem(
        participant=participant, utterance=posted["utterance"], client_ms=posted["t"] or 0.0
    )
    target = prolific_url(participant, survey_settings_for(study=participant.study))
    if target:
        return HttpResponseRedirect(target)
    return redirect(step_url(participant))


@require_http_methods(["GET", "POST"])
@participant_step(State.QUESTIONS)
def question(request: HttpRequest, participant: Participant, which: str) -> HttpResponse:
    """Ask Q1 (one object) or Q2 (all that apply) by clicks on the scene's hotspots."""
    if request.method == "POST":
        # The service checks the question against the participant's order itself.
        posted = AnswerForm.posted(request.POST)
        answer_record(
            participant=participant, question=which, chosen=posted["object"], none=posted["none"]
        )
        return redirect(step_url(participant))
    current = current_question(participant)
    if which != current:
        if request.method == "GET":
            return redirect(step_url(participant))
        return step_error(
            request,
            participant,
            "This question was already answered; nothing was changed."
            if which in Question.values
            else "Unknown question.",
        )
    settings = survey_settings_for(study=participant.study)
    first, _ = question_sequence(participant)
    number = 1 if which == first else 2
    # A reload shows the choice made so far: every click was logged as it was given.
    # The objects once: the choice so far is checked against them, and the scene draws them.
    objects = list(participant.study.scene_objects.order_by("order"))
    chosen, none = current_choice(
        participant=participant, question=which, known=[o.slug for o in objects]
    )
    scene = _scene_context(participant, chosen=chosen, objects=objects)
    return render(
        request,
        "survey/question.html",
        {
            **scene,
            "question": which,
            "multiple": which == Question.Q2,
            "phrase": QUESTION_TEXT[which],
            "number": number,
            "chosen_labels": [obj.label for obj in scene["objects"] if obj.chosen],
            "any_chosen": bool(chosen),
            "none_chosen": none and settings.none_option,
            "none_option": settings.none_option,
            "events_url": reverse(
                "survey:events", args=[participant.study.slug, token_sign(participant)]
            ),
        },
    )


# The rating scale's points, its two ends named.
RATING_ENDS = {RATING_MIN: "Very unnatural", RATING_MAX: "Very natural"}


@require_http_methods(["GET", "POST"])
@participant_step(State.RATING)
def rate(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Show the continuation filled with the participant's form and take its 1-7 rating."""
    if request.method == "POST":
        posted = RatingForm.posted(request.POST)
        rating_record(participant=participant, value=posted["value"])
        return redirect(step_url(participant))
    offered = participant_offer(participant=participant)
    if offered is None:
        rating_skip(participant=participant)
        return redirect(step_url(participant))
    _, offer = offered
    return render(
        request,
        "survey/rating.html",
        {
            **_scene_context(participant),
            "sentence": offer.sentence,
            "points": range(RATING_MIN, RATING_MAX + 1),
            # A reload shows the point chosen so far: every choice was logged as it was given.
            "chosen": current_point(participant=participant),
            "events_url": reverse(
                "survey:events", args=[participant.study.slug, token_sign(participant)]
            ),
            "ends": RATING_ENDS,
        },
    )


@require_http_methods(["GET", "POST"])
@participant_step(State.ATTENTION)
def attention(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Ask the participant to recognise the scene among the shuffled distractor scenes."""
    if request.method == "POST":
        choice = AttentionForm.posted(request.POST)["choice"]
        participant_attention(participant=participant, choice=choice)
        return redirect(step_url(participant))
    study = participant.study
    args = [study.slug, token_sign(participant)]
    # Fetched through the participation: no URL tells the scene from the distractors.
    options = [
        {"index": i, "url": reverse("survey:attention-picture", args=[*args, i])}
        for i in range(len(attention_options(participant)))
    ]
    return render(
        request,
        "survey/attention.html",
        {
            "participant": participant,
            "study": study,
            "options": options,
            "progress": progress_of(participant),
        },
    )


# The steps whose pages draw the scene.
SCENE_STEPS = (State.MEMORISE, State.LISTEN, State.QUESTIONS, State.RATING)


@participation_file(*SCENE_STEPS, over="The scene is not shown at this step.")
def scene_picture(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Serve the scene's picture to a participant at a step that draws it."""
    return private_file(study_medium(participant.study.scene.image.name))


@participation_file(State.ATTENTION, over="The attention check is over.")
def attention_picture(request: HttpRequest, participant: Participant, index: int) -> HttpResponse:
    """Serve one picture of the participant's attention check while the check is open."""
    options = attention_options(participant)
    if not 0 <= index < len(options):
        return not_served("No such picture.", 404)
    study = participant.study
    pk = options[index]
    image = study.scene.image if pk is None else study.distractors.get(pk=pk).image
    return private_file(study_medium(image.name))


@require_http_methods(["GET", "POST"])
@participant_step(State.DEMOGRAPHICS)
def demographics(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Ask age, gender and native language, then complete the participation."""
    form = DemographicsForm(request.POST or None)
    if request.method == "POST":
        if not form.is_valid():
            return _demographics_page(request, participant, form, status=400)
        participant_demographics(participant=participant, **form.cleaned_data)
        settings = survey_settings_for(study=participant.study)
        if participant.platform == Participant.Platform.PROLIFIC:
            target = prolific_url(participant, settings)
            if target:
                # The row is committed by now, so the participant leaves only with saved data.
                return HttpResponseRedirect(target)
        return redirect(step_url(participant))
    return _demographics_page(request, participant, form)


def _demographics_page(
    request: HttpRequest, participant: Participant, form: DemographicsForm, *, status: int = 200
) -> HttpResponse:
    """Render the demographics form, with its errors after a post it refused."""
    return render(
        request,
        "survey/demographics.html",
        {
            "participant": participant,
            "study": participant.study,
            "form": form,
            "progress": progress_of(participant),
            # Prolific participants go straight back to Prolific: this page shows them the link.
            "withdrawal_url": withdrawal_url(participant),
        },
        status=status,
    )


@require_GET
@participant_step(State.COMPLETED)
def finish(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Show the completion code, the way back to Prolific, or the MTurk submit form."""
    return render(request, "survey/finish.html", _end_context(participant))


@require_GET
@participant_step(State.TECHNICAL_PROBLEM)
def problem_end(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Show the end of a participation stopped by a technical problem, and the way back."""
    return render(request, "survey/technical_problem.html", _end_context(participant))


@require_POST
@participant_page
def events(request: HttpRequest, slug: str, token: str) -> JsonResponse:
    """Store a batch of the participant's audio and click events sent by the page."""
    participant = token_participant(slug, token)
    if participant is None:
        return JsonResponse({"error": "Unknown participant."}, status=404)
    try:
        posted = events_posted(request.read(MAX_EVENTS_BODY_BYTES + 1))
    except BodyError as error:
        return JsonResponse({"error": str(error)}, status=error.status)
    try:
        stored = events_record(participant=participant, events=posted)
    except StepError as error:
        return JsonResponse({"error": error.message}, status=400)
    return JsonResponse({"stored": stored})
