"""What every participant page shares: the cookie, the signed URL of each step, its decorators."""

from functools import wraps
from pathlib import PurePosixPath

from django.conf import settings as django_settings
from django.http import (
    HttpRequest,
    HttpResponse,
)
from django.shortcuts import redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET

from studies.models import Study
from survey.errors import StepError
from survey.framing import participant_page
from survey.models import (
    Participant,
    State,
    SurveySettings,
)
from survey.rating_selectors import (
    status_on,
)
from survey.selectors.participants import participant_by_token
from survey.selectors.settings import survey_settings_for
from survey.selectors.steps import (
    Progress,
    first_question_answered,
    participant_progress,
    question_sequence,
)
from survey.signatures import cookie_sign, cookie_unsign, token_sign, token_unsign, withdrawal_sign

COOKIE_MAX_AGE = 30 * 24 * 3600


STATE_ORDER = list(State.values)
MTURK_SUBMIT = {
    SurveySettings.MTurkMode.SANDBOX: "https://workersandbox.mturk.com/mturk/externalSubmit",
    SurveySettings.MTurkMode.LIVE: "https://www.mturk.com/mturk/externalSubmit",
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
