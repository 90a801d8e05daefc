"""Participant pages of the headphone screening: the level calibration, the tests, the way out."""

from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.urls import reverse
from django.views.decorators.http import require_GET, require_http_methods

from studies.views import media
from survey.forms import ScreenAnswerForm
from survey.models import SCREEN_STATES, Participant, State
from survey.screens import calibration_stimulus, trial_timing, trials_of
from survey.selectors.settings import survey_settings_for
from survey.services.screening import participant_calibrated, screen_answer, screen_of_state
from survey.signatures import token_sign
from survey.views.participation import (
    _end_context,
    not_served,
    opaque_name,
    opaque_pick,
    participant_step,
    participation_file,
    private_file,
    progress_of,
    step_url,
)
from survey.views.steps import AUDIO_STALL_SECONDS

ORDINALS = ("first", "second", "third")


def _args(participant: Participant) -> list[str]:
    return [participant.study.slug, token_sign(participant)]


@require_http_methods(["GET", "POST"])
@participant_step(State.CALIBRATION)
def calibration(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Play a steady sound to set a comfortable level on, then go on to the headphone test."""
    if request.method == "POST":
        participant_calibrated(participant=participant)
        return redirect(step_url(participant))
    stimulus = calibration_stimulus(participant.study)
    name = opaque_name(0, stimulus.audio.name) if stimulus else "0.wav"
    return render(
        request,
        "survey/calibration.html",
        {
            "participant": participant,
            "study": participant.study,
            "sound_url": reverse("survey:calibration-sound", args=[*_args(participant), name]),
            "problem_url": reverse("survey:technical-problem", args=_args(participant)),
            "stall_seconds": AUDIO_STALL_SECONDS,
            "progress": progress_of(participant),
        },
    )


@participation_file(State.CALIBRATION, over="The calibration is over.")
def calibration_sound(request: HttpRequest, participant: Participant, name: str) -> HttpResponse:
    """Serve the study's calibration sound to a participant at the calibration."""
    stimulus = calibration_stimulus(participant.study)
    if stimulus is None or opaque_pick(name, [stimulus.audio.name]) is None:
        return not_served("No such sound.", 404)
    return private_file(media(request, stimulus.audio.name))


@require_http_methods(["GET", "POST"])
@participant_step(*SCREEN_STATES.values())
def screen(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Play one trial of the headphone test and take the participant's answer (1, 2 or 3)."""
    if request.method == "POST":
        posted = ScreenAnswerForm.posted(request.POST)
        screen_answer(participant=participant, position=posted["trial"], answer=posted["answer"])
        return redirect(step_url(participant))
    which = screen_of_state(participant.state)
    trials = trials_of(participant, which)
    current = next(trial for trial in trials if trial.answer is None)
    name = opaque_name(0, current.stimulus.audio.name)
    return render(
        request,
        "survey/screen.html",
        {
            "participant": participant,
            "study": participant.study,
            "screen": which,
            "trial": current,
            "trials": len(trials),
            "timing": trial_timing(which),
            "ordinals": ORDINALS,
            "sound_url": reverse(
                "survey:screen-sound", args=[*_args(participant), current.position, name]
            ),
            "problem_url": reverse("survey:technical-problem", args=_args(participant)),
            "stall_seconds": AUDIO_STALL_SECONDS,
            "progress": progress_of(participant),
        },
    )


@participation_file(*SCREEN_STATES.values(), over="The headphone test is over.")
def screen_sound(
    request: HttpRequest, participant: Participant, trial: int, name: str
) -> HttpResponse:
    """Serve the sound of the trial the participant is at, and of no other trial."""
    found = (
        participant.screen_trials.filter(
            screen=screen_of_state(participant.state), answer__isnull=True
        )
        .select_related("stimulus")
        .order_by("position")
        .first()
    )
    if found is not None and found.position != trial:
        return not_served("This trial is not the one being played.", 403)
    if found is None or opaque_pick(name, [found.stimulus.audio.name]) is None:
        return not_served("No such sound.", 404)
    return private_file(media(request, found.stimulus.audio.name))


@require_GET
@participant_step(State.SCREENED_OUT)
def screened_out(request: HttpRequest, participant: Participant) -> HttpResponse:
    """Show the end of a participation that failed the headphone test, and the way back."""
    settings = survey_settings_for(study=participant.study)
    return render(
        request,
        "survey/screened_out.html",
        {**_end_context(participant), "outcome": settings.screen_fail},
    )
