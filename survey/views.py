"""Participant pages of the listening study and the researcher's dashboard and exports."""

import contextlib
import random
import secrets
from collections.abc import Collection
from dataclasses import replace
from functools import wraps
from pathlib import Path, PurePosixPath

from django.conf import settings as django_settings
from django.contrib import messages
from django.http import (
    FileResponse,
    Http404,
    HttpRequest,
    HttpResponse,
    HttpResponseRedirect,
    JsonResponse,
)
from django.shortcuts import get_object_or_404, redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from studies.access import study_required
from studies.audio import AUDIO_TYPES, audio_sources
from studies.bodies import BodyError
from studies.media import MediaError
from studies.models import Study
from studies.prefixes import RENDITION_TYPES
from studies.views import MEDIA_POLICY, stored_file, study_medium
from survey import exports
from survey.audio import AUDIO_CHECK_WORDS, audio_check_files
from survey.audit import audit_record
from survey.entry import Entry
from survey.errors import NotOpen, RatingProblems, Refused, StepError
from survey.forms import (
    AnswerForm,
    AttentionForm,
    AudioCheckForm,
    ConsentForm,
    ContinuationForm,
    ContinuationsFillForm,
    DemographicsForm,
    EntryError,
    RatingForm,
    RatingSetupForm,
    SurveySettingsForm,
    TechnicalProblemForm,
    cookie_sign,
    cookie_unsign,
    entry_from_query,
    entry_sign,
    entry_unsign,
    events_posted,
    is_mturk_preview,
    test_run_value,
    token_sign,
    token_unsign,
    withdrawal_sign,
)
from survey.framing import participant_page
from survey.models import (
    RATING_MAX,
    RATING_MIN,
    DataAudit,
    Participant,
    Question,
    State,
    SurveySettings,
)
from survey.presenters import object_drawings
from survey.prolific.forms import ProlificTokenForm
from survey.prolific.selectors import prolific_link_for, prolific_token_set
from survey.rating_selectors import (
    current_point,
    forms_taken_from,
    participant_offer,
    rating_cells,
    rating_counts,
    rating_on,
    status_on,
)
from survey.selectors import (
    Progress,
    attention_options,
    current_choice,
    entry_check,
    first_question_answered,
    listening,
    participant_by_token,
    participant_of_worker,
    participant_progress,
    participant_seed,
    plays_utterance_files,
    question_sequence,
    study_for_participants,
    study_problems,
    survey_settings_for,
)
from survey.selectors import dashboard as dashboard_data
from survey.services.answers import answer_record
from survey.services.cells import cell_rendition_ensure, survey_settings_update
from survey.services.consent import ConsentChanged, consent_sha256
from survey.services.continuations import (
    continuation_set,
    continuations_fill,
    rating_setup_update,
)
from survey.services.events import MAX_EVENTS_BODY_BYTES, events_record
from survey.services.participants import (
    AUDIO_STEPS,
    MAX_AUDIO_CHECK_ATTEMPTS,
    decline_record,
    participant_attention,
    participant_audio_check,
    participant_demographics,
    participant_join,
    participant_listened,
    participant_memorised,
    participant_technical_problem,
)
from survey.services.ratings import rating_record, rating_skip
from survey.throttles import entry_throttled

COOKIE_MAX_AGE = 30 * 24 * 3600
# How long the player waits for a recording that buffers or stalls before calling it a failure.
AUDIO_STALL_SECONDS = 15
STATE_ORDER = list(State.values)
MTURK_SUBMIT = {
    SurveySettings.MTurkMode.SANDBOX: "https://workersandbox.mturk.com/mturk/externalSubmit",
    SurveySettings.MTurkMode.LIVE: "https://www.mturk.com/mturk/externalSubmit",
}
QUESTION_TEXT = {
    Question.Q1: "it",
    Question.Q2: "that",
}


def cookie_name(study: Study) -> str:
    """Return the name of the cookie that brings a browser back to its participation."""
    return f"survey-{study.slug}"


def _cookie_flags() -> dict:
    """Return the participant cookie's flags: the session cookie's, so one set-up covers both."""
    return {
        "secure": django_settings.SESSION_COOKIE_SECURE,
        "httponly": django_settings.SESSION_COOKIE_HTTPONLY,
        "samesite": django_settings.SESSION_COOKIE_SAMESITE,
    }


def remember(response: HttpResponse, participant: Participant) -> HttpResponse:
    """Set the cookie that brings the participant's browser back to their current step."""
    response.set_cookie(
        cookie_name(participant.study),
        cookie_sign(participant),
        max_age=COOKIE_MAX_AGE,
        **_cookie_flags(),
    )
    return response


def remembered(request: HttpRequest, study: Study) -> Participant | None:
    """Return the participant of study whose cookie this browser holds, if any."""
    raw = cookie_unsign(request.COOKIES.get(cookie_name(study), ""), slug=study.slug)
    return participant_by_token(slug=study.slug, token=raw) if raw else None


def current_question(participant: Participant) -> str:
    """Return the first unanswered question of the participant's order."""
    first, second = question_sequence(participant)
    return second if first_question_answered(participant) else first


def step_url(participant: Participant) -> str:
    """Return the URL of the participant's current step."""
    args = [participant.study.slug, token_sign(participant)]
    names = {
        State.AUDIO_CHECK: "survey:audio-check",
        State.CALIBRATION: "survey:calibration",
        State.SCREEN_ANTIPHASE: "survey:screen",
        State.SCREEN_HUGGINS: "survey:screen",
        State.SCREENED_OUT: "survey:screened-out",
        State.MEMORISE: "survey:memorise",
        State.LISTEN: "survey:listen",
        State.RATING: "survey:rate",
        State.ATTENTION: "survey:attention",
        State.DEMOGRAPHICS: "survey:demographics",
        State.COMPLETED: "survey:finish",
        State.TECHNICAL_PROBLEM: "survey:problem-end",
    }
    if participant.state == State.QUESTIONS:
        return reverse("survey:question", args=[*args, current_question(participant)])
    if participant.state == State.CONSENT:
        return reverse("survey:entry", args=[participant.study.slug])
    return reverse(names[participant.state], args=args)


def withdrawal_url(participant: Participant) -> str:
    """Return the participant's own withdrawal link (a path; it works after the study ended)."""
    return reverse("survey:withdraw", args=[participant.study.slug, withdrawal_sign(participant)])


def progress_of(participant: Participant) -> Progress:
    """Return step k of n of the participant's current step."""
    question = 2 if first_question_answered(participant) else 1
    # Whoever was given the sound check has it among their steps, whatever the setting now says.
    rates = bool(participant.rating_source)
    return participant_progress(
        state=participant.state,
        audio_check=bool(participant.audio_check_word),
        question=question,
        questions=not rates or status_on(study=participant.study),
        rating=rates,
        headphone_screen=participant.headphone_screen,
    )


def step_error(request: HttpRequest, participant: Participant | None, message: str) -> HttpResponse:
    """Render a clear 400 page that leads back to the participant's current step."""
    return render(
        request,
        "survey/error.html",
        {
            "message": message,
            "study": participant.study if participant else None,
            "continue_url": step_url(participant) if participant else None,
            "progress": progress_of(participant) if participant else None,
        },
        status=400,
    )


def token_participant(slug: str, token: str) -> Participant | None:
    """Return the participant whose signed token is in a participation URL, if it is valid."""
    raw = token_unsign(token, slug=slug)
    return participant_by_token(slug=slug, token=raw) if raw else None


def participant_step(*states: str):
    """Resolve the participant from the URL token; lead any other step's visitor to their own."""

    def decorator(view):
        @wraps(view)
        @participant_page
        def wrapper(request: HttpRequest, slug: str, token: str, **kwargs):
            participant = token_participant(slug, token)
            if participant is None:
                return render(
                    request, "survey/error.html", {"message": "This link is not valid."}, status=404
                )
            if participant.state not in states:
                if request.method == "GET":
                    return redirect(step_url(participant))
                ahead = STATE_ORDER.index(participant.state) < max(map(STATE_ORDER.index, states))
                return step_error(
                    request,
                    participant,
                    "This step is not open yet; nothing was changed."
                    if ahead
                    else "This step was already answered; nothing was changed.",
                )
            try:
                return view(request, participant, **kwargs)
            except StepError as error:
                if not Participant.objects.filter(pk=participant.pk).exists():
                    # Withdrawn while this step was on its way: there is no step to go back to.
                    return render(
                        request, "survey/withdrawn.html", {"study": participant.study}, status=410
                    )
                return step_error(request, participant, error.message)

        return wrapper

    return decorator


def _participants_study(slug: str) -> Study:
    """Return the study slug as its participant pages load it, or raise Http404."""
    study = study_for_participants(slug=slug)
    if study is None:
        raise Http404("No such study.")
    return study


def _scene_context(participant: Participant, *, chosen: Collection[str] = ()) -> dict:
    """Return what every page that draws the scene shows: the study, its scene and objects."""
    study = participant.study
    scene = study.scene
    objects = object_drawings(
        list(study.scene_objects.order_by("order")),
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


@require_GET
@participant_page
@entry_throttled
def entry(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's welcome and consent page for a platform, direct or test-run link."""
    study = _participants_study(slug)
    if study.status != Study.LIVE and "test" not in request.GET:
        return _entry_not_live(request, study)
    if study_problems(study=study):
        return render(
            request,
            "survey/error.html",
            {"study": study, "message": "This study is not open yet. Please try again later."},
            status=503,
        )
    if is_mturk_preview(request.GET):
        return render(request, "survey/preview.html", {"study": study})
    try:
        entry_data = entry_from_query(request.GET, study=study)
    except EntryError as error:
        return render(request, "survey/error.html", {"message": str(error)}, status=400)
    known = remembered(request, study)
    if known is not None and (not entry_data.worker_id or known.worker_id == entry_data.worker_id):
        return redirect(step_url(known))
    try:
        existing = entry_check(study=study, entry=entry_data)
    except Refused as refusal:
        return render(request, "survey/refused.html", {"study": study, "message": refusal.message})
    if existing is not None:
        return remember(redirect(step_url(existing)), existing)
    return consent_page(request, study, entry_data)


def consent_page(
    request: HttpRequest, study: Study, entry_data: Entry, *, changed: str = ""
) -> HttpResponse:
    """Render the consent page, its form signed with the text it shows (changed: why again)."""
    # The signed hash lets the agreement record exactly the wording this page showed.
    entry_data = replace(entry_data, consent_sha256=consent_sha256(study.consent_text))
    signed = entry_sign(entry_data, secrets.token_urlsafe(24), study=study)
    return render(
        request,
        "survey/consent.html",
        {
            "study": study,
            "form": ConsentForm(initial={"entry": signed}),
            "entry": entry_data,
            "changed": changed,
            "progress": participant_progress(
                state=State.CONSENT,
                audio_check=survey_settings_for(study=study).audio_check,
                questions=status_on(study=study),
                rating=rating_on(study=study),
                headphone_screen=survey_settings_for(study=study).headphone_screen,
            ),
        },
        status=409 if changed else 200,
    )


# Where a participant goes when the study is not open: Prolific's own page, where they return it.
PROLIFIC_HOME = "https://app.prolific.com/"


def _entry_not_live(request: HttpRequest, study: Study) -> HttpResponse:
    """Send a returning participant of a draft or closed study on, and tell a newcomer why not."""
    if is_mturk_preview(request.GET):
        return render(request, "survey/preview.html", {"study": study, "not_open": study.status})
    known = remembered(request, study)
    if known is not None:
        return redirect(step_url(known))
    try:
        entry_data = entry_from_query(request.GET, study=study)
    except EntryError:
        entry_data = None
    if entry_data is not None:
        existing = participant_of_worker(
            study=study, platform=entry_data.platform, worker_id=entry_data.worker_id
        )
        if existing is not None:
            return remember(redirect(step_url(existing)), existing)
    platform = entry_data.platform if entry_data else Participant.Platform.DIRECT
    return not_open(request, study, status=study.status, platform=platform)


def not_open(request: HttpRequest, study: Study, *, status: str, platform: str) -> HttpResponse:
    """Tell a newcomer that study is a draft or closed, with the way back to their platform."""
    return render(
        request,
        "survey/not_open.html",
        {
            "study": study,
            "closed": status == Study.CLOSED,
            "platform": platform,
            "prolific_home": PROLIFIC_HOME,
        },
        # A draft opens later (try again); a closed study is over.
        status=503 if status == Study.DRAFT else 200,
    )


@require_POST
@participant_page
def consent(request: HttpRequest, slug: str) -> HttpResponse:
    """Start the participation of a participant who agreed, or count a decline."""
    study = _participants_study(slug)
    try:
        posted = ConsentForm.posted(request.POST)
        entry_data, token = entry_unsign(posted["entry"], study=study)
    except (StepError, EntryError) as error:
        return render(request, "survey/error.html", {"message": str(error)}, status=400)
    if posted["decision"] == "decline":
        decline_record(study=study)
        return render(request, "survey/declined.html", {"study": study})
    try:
        participant = participant_join(study=study, entry=entry_data, token=token)
    except ConsentChanged as changed:
        return consent_page(request, study, entry_data, changed=changed.message)
    except NotOpen as refusal:
        return not_open(request, study, status=refusal.status, platform=entry_data.platform)
    except Refused as refusal:
        return render(request, "survey/refused.html", {"study": study, "message": refusal.message})
    except StepError as error:
        return render(request, "survey/error.html", {"message": error.message}, status=400)
    return remember(redirect(step_url(participant)), participant)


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


def opaque_name(index: int, stored_name: str) -> str:
    """Return the name a participation URL gives a file: its index and suffix, never its name."""
    # The suffix stays, so that the browser and a proxy see the kind of file it is.
    return f"{index}{PurePosixPath(stored_name).suffix.lower()}"


def opaque_pick(name: str, stored_names: list[str]) -> int | None:
    """Return the index of the file that opaque_name named name, or None for no such file."""
    index, _, suffix = name.partition(".")
    if not index.isdigit() or int(index) >= len(stored_names):
        return None
    if PurePosixPath(stored_names[int(index)]).suffix.lower() != f".{suffix}":
        return None
    return int(index)


def private_file(response: HttpResponse) -> HttpResponse:
    """Keep a file served through a participation out of caches, and its stored name unsaid."""
    # Each request asks again, as the answer depends on the step; the file's own name could
    # tell a check's answer.
    response["Cache-Control"] = "no-store"
    if "Content-Disposition" in response:
        del response["Content-Disposition"]
    return response


def not_served(message: str, status: int) -> HttpResponse:
    """Answer a participation's file request that is refused, in plain text."""
    return HttpResponse(message, status=status, content_type="text/plain")


def participation_file(*states: str, over: str):
    """Resolve a participation file's participant from the URL token, served only at states."""

    def decorator(view):
        @require_GET
        @participant_page
        @wraps(view)
        def wrapper(request: HttpRequest, slug: str, token: str, **kwargs) -> HttpResponse:
            participant = token_participant(slug, token)
            if participant is None:
                return not_served("This link is not valid.", 404)
            if participant.state not in states:
                return not_served(over, 403)
            return view(request, participant, **kwargs)

        return wrapper

    return decorator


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
    # Without a file to play, the page's failure exit ends the participation, uncounted.
    with contextlib.suppress(MediaError):
        cell = cell_rendition_ensure(cell=cell)
    # The page offers what the replay policy still allows: a reload resumes a run cut short
    # (at heard.resume_at), and a recording heard as often as allowed is not handed over again.
    audio = []
    if cell.media and heard.may_play:
        # One file, cut to end with the prefix: it plays as the prefix's last part.
        url = _listen_audio_url(args, cell.prefix, 0, cell.media.name)
        kind = RENDITION_TYPES.get(PurePosixPath(cell.media.name).suffix, "")
        audio.append(
            {
                "utterance": cell.prefix,
                "url": url,
                "sources": [{"url": url, "type": kind}],
                # A video recording's prefix is watched: the speaker's gaze and gestures show.
                "video": kind.startswith("video/"),
            }
        )
    elif heard.may_play and plays_utterance_files(cell):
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
            "video": any(track.get("video") for track in audio),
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
        return private_file(stored_file(cell.media.name, RENDITION_TYPES.get(suffix)))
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
    return private_file(study_medium(files[index].name))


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
    chosen, none = current_choice(participant=participant, question=which)
    scene = _scene_context(participant, chosen=chosen)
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


def prolific_url(participant: Participant, settings: SurveySettings) -> str:
    """Return the Prolific completion URL with the participant's stored code ('' without one)."""
    if participant.platform != Participant.Platform.PROLIFIC or not participant.prolific_code:
        return ""
    joiner = "&" if "?" in settings.prolific_completion_url else "?"
    return f"{settings.prolific_completion_url}{joiner}cc={participant.prolific_code}"


def _end_context(participant: Participant) -> dict:
    """Return what the finish and technical-problem pages show: the code and the way back."""
    settings = survey_settings_for(study=participant.study)
    return {
        "participant": participant,
        "study": participant.study,
        "progress": progress_of(participant),
        "prolific": participant.platform == Participant.Platform.PROLIFIC,
        "prolific_url": prolific_url(participant, settings),
        "mturk_submit": MTURK_SUBMIT[settings.mturk_mode]
        if participant.platform == Participant.Platform.MTURK
        else "",
        "withdrawal_url": withdrawal_url(participant),
    }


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


@study_required
@require_GET
def dashboard(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the live per-cell counts of a study, recent activity and the test-run link."""
    study = get_object_or_404(Study, slug=slug)
    context = {
        "study": study,
        "data": dashboard_data(study=study),
        "settings": survey_settings_for(study=study),
        "exports": exports.KINDS,
        "ratings": rating_counts(study=study) if rating_on(study=study) else None,
        "prolific": prolific_link_for(study=study),
    }
    template = (
        "survey/_dashboard_stats.html" if request.GET.get("fragment") else "survey/dashboard.html"
    )
    return render(request, template, context)


@study_required
@require_http_methods(["GET", "POST"])
def settings_page(request: HttpRequest, slug: str) -> HttpResponse:
    """Edit the study's survey settings: targets, procedure and the platforms' codes."""
    study = get_object_or_404(Study, slug=slug)
    form = SurveySettingsForm(request.POST or None, instance=survey_settings_for(study=study))
    if request.method == "POST" and form.is_valid():
        survey_settings_update(study=study, **form.cleaned_data)
        messages.success(request, "Survey settings saved; the condition cells follow them.")
        return redirect("survey:settings", study.slug)
    status = 400 if form.is_bound else 200
    link = prolific_link_for(study=study)
    context = {
        "study": study,
        "form": form,
        "prolific_link": link,
        "prolific_token_set": prolific_token_set(link),
        "prolific_token_form": ProlificTokenForm(),
    }
    return render(request, "survey/settings.html", context, status=status)


def _rating_page(
    request: HttpRequest, study: Study, *, setup=None, problems=(), status: int = 200
) -> HttpResponse:
    """Render the rating set-up: what participants answer, the sources, every cell's continuation."""
    settings = survey_settings_for(study=study)
    setup = setup or RatingSetupForm(
        initial={"items": settings.items, "sources": settings.rating_sources}
    )
    context = {
        "study": study,
        "setup": setup,
        "problems": problems,
        "cells": rating_cells(study=study),
        "objects": list(study.scene_objects.order_by("order")),
        "sources": settings.rating_sources,
        "taken_from": forms_taken_from(study=study),
    }
    return render(request, "survey/rating_setup.html", context, status=status)


@study_required
@require_http_methods(["GET", "POST"])
def rating_setup(request: HttpRequest, slug: str) -> HttpResponse:
    """Set up the rating item: what participants answer and which form sources it compares."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "GET":
        return _rating_page(request, study)
    setup = RatingSetupForm(request.POST)
    if not setup.is_valid():
        return _rating_page(request, study, setup=setup, status=400)
    try:
        rating_setup_update(study=study, **setup.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, setup=setup, problems=error.problems, status=400)
    messages.success(request, "Rating settings saved.")
    return redirect("survey:rating", study.slug)


@study_required
@require_POST
def rating_continuation(request: HttpRequest, slug: str) -> HttpResponse:
    """Store one cell's continuation: its object, the object's name and the sentence."""
    study = get_object_or_404(Study, slug=slug)
    form = ContinuationForm(request.POST)
    if not form.is_valid():
        problems = [
            f"{form[name].label}: {' '.join(errors)}" for name, errors in form.errors.items()
        ]
        return _rating_page(request, study, problems=problems, status=400)
    try:
        continuation_set(study=study, **form.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, problems=error.problems, status=400)
    data = form.cleaned_data
    messages.success(request, f"Continuation of {data['monologue']} prefix {data['prefix']} saved.")
    return redirect(
        f"{reverse('survey:rating', args=[study.slug])}#cell-{data['monologue']}-{data['prefix']}"
    )


@study_required
@require_POST
def rating_continuations_fill(request: HttpRequest, slug: str) -> HttpResponse:
    """Give every cell the same continuation (those without one, or all of them)."""
    study = get_object_or_404(Study, slug=slug)
    form = ContinuationsFillForm(request.POST)
    if not form.is_valid():
        problems = [
            f"{form[name].label}: {' '.join(errors)}" for name, errors in form.errors.items()
        ]
        return _rating_page(request, study, problems=problems, status=400)
    try:
        filled = continuations_fill(study=study, **form.cleaned_data)
    except RatingProblems as error:
        return _rating_page(request, study, problems=error.problems, status=400)
    messages.success(request, f"Continuation given to {filled} cells.")
    return redirect("survey:rating", study.slug)


@study_required(write=True)
@require_GET
def test_run(request: HttpRequest, slug: str) -> HttpResponse:
    """Open the study as a flagged test participant that is never counted."""
    study = get_object_or_404(Study, slug=slug)
    url = reverse("survey:entry", args=[study.slug])
    response = redirect(f"{url}?test={test_run_value(study)}")
    # A test run must start afresh, not resume an earlier test participant of this browser.
    response.delete_cookie(cookie_name(study), samesite=_cookie_flags()["samesite"])
    return response


@study_required
@require_GET
def export(request: HttpRequest, slug: str, kind: str) -> HttpResponse:
    """Download one of the study's CSV exports."""
    study = get_object_or_404(Study, slug=slug)
    if kind not in exports.KINDS:
        return HttpResponse("Unknown export.", status=404, content_type="text/plain")
    response = HttpResponse(content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-{exports.KINDS[kind]}"'
    rows = exports.write(kind=kind, study=study, stream=response)
    audit_record(
        study=study,
        action=DataAudit.Action.EXPORT,
        user=request.user,
        detail=f"{exports.KINDS[kind]}: {rows} row(s).",
    )
    return response
