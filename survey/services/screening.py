"""Writes of the headphone screening: its stored sounds, the calibration and each trial's answer."""

import hashlib
import random
import secrets
from typing import Any

import numpy as np
from django.core.files.base import ContentFile
from django.db import transaction
from django.utils import timezone

from studies.models import Study
from survey import headphones
from survey.errors import StepError
from survey.models import (
    SCREEN_STATES,
    SCREENS_OF,
    Participant,
    Screen,
    ScreenStimulus,
    ScreenTrial,
    State,
    SurveySettings,
)
from survey.selectors.participants import participant_seed
from survey.services.cells import cell_assign
from survey.services.codes import completion_codes
from survey.services.steps import (
    CLOCK_TOLERANCE_SECONDS,
    LISTEN_FRACTION,
    seconds_since,
    step_advance,
    step_expect,
)

# The steps before any cell is assigned whose sound may fail to play.
SCREENING_STEPS = (State.AUDIO_CHECK, State.CALIBRATION, *SCREEN_STATES.values())
ANSWERS = (1, 2, 3)
TRIALS = {Screen.ANTIPHASE: headphones.antiphase_trial, Screen.HUGGINS: headphones.huggins_trial}


def _rng(study: Study, *parts: object) -> np.random.Generator:
    """Return the generator of one stored sound: the same study and sound draw the same noise."""
    text = ":".join(str(part) for part in (study.pk, *parts))
    return np.random.default_rng(int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big"))


def _store(*, study: Study, screen: str, index: int, answer: int, signal: np.ndarray) -> None:
    stimulus = ScreenStimulus(
        study=study,
        screen=screen,
        index=index,
        answer=answer,
        seconds=round(len(signal) / headphones.RATE, 3),
    )
    # A random name, so that the stored file's name says nothing of its answer.
    name = f"{secrets.token_urlsafe(18)}.wav"
    stimulus.audio.save(name, ContentFile(headphones.wav_bytes(signal)), save=False)
    stimulus.save()


def _stored(study: Study) -> set[tuple[str, int]]:
    return set(ScreenStimulus.objects.filter(study=study).values_list("screen", "index"))


@transaction.atomic
def screen_stimuli_ensure(
    *, study: Study, screens: tuple[str, ...] | None = None, trials: int | None = None
) -> int:
    """Make and store the sounds the study's headphone screening lacks; return how many.

    screens and trials default to the study's setting; a participant's own screening (given at
    consent, the setting changed since) passes its own.
    """
    settings = SurveySettings.objects.filter(study=study).first()
    if screens is None:
        screens = SCREENS_OF[settings.headphone_screen] if settings else ()
    if trials is None:
        trials = settings.screen_trials if settings else 0
    if not screens:
        return 0
    wanted = {(Screen.CALIBRATION, 0), *((s, i) for s in screens for i in range(trials))}
    if wanted <= _stored(study):
        return 0  # the usual case, without a lock: every participant entering passes here
    # Locking the settings row keeps two requests from making the same sound at once.
    SurveySettings.objects.select_for_update().filter(study=study).first()
    have = _stored(study)
    made = 0
    if (Screen.CALIBRATION, 0) not in have:
        signal = headphones.calibration_sound(_rng(study, Screen.CALIBRATION))
        _store(study=study, screen=Screen.CALIBRATION, index=0, answer=0, signal=signal)
        made += 1
    for screen in screens:
        answers = headphones.balanced_answers(trials, _rng(study, screen, "answers"))
        for index, answer in enumerate(answers):
            if (screen, index) in have:
                continue
            signal = TRIALS[screen](answer, _rng(study, screen, index))
            _store(study=study, screen=screen, index=index, answer=answer, signal=signal)
            made += 1
    return made


@transaction.atomic
def screen_stimuli_copy(*, source: Study, copy: Study) -> None:
    """Make the sounds of a copied study's screening (registered for study_duplicate)."""
    screen_stimuli_ensure(study=copy)


def screening_or_assign(
    *, participant: Participant, settings: SurveySettings, expected: str, **fields: Any
) -> None:
    """Move a participant past consent (or the sound check) to the calibration, or assign a cell."""
    plan = fields.get("headphone_screen", participant.headphone_screen)
    if not SCREENS_OF[plan]:
        cell_assign(participant=participant, settings=settings, expected=expected, **fields)
        return
    # Sounds a setting made outside the settings page (an import) lacks are made now.
    screen_stimuli_ensure(study=participant.study, screens=SCREENS_OF[plan])
    step_advance(participant, expected=expected, to=State.CALIBRATION, **fields)


def _screen_begin(
    *, participant: Participant, settings: SurveySettings, screen: str, expected: str
) -> None:
    """Enter a headphone test: store its trials in the participant's own (seeded) order."""
    wanted = settings.screen_trials
    # The participant's own screening, whatever the setting says now.
    screen_stimuli_ensure(study=participant.study, screens=(screen,), trials=wanted)
    stimuli = list(
        ScreenStimulus.objects.filter(
            study=participant.study, screen=screen, index__lt=wanted
        ).order_by("index")
    )
    random.Random(participant_seed(participant, f"screen-{screen}")).shuffle(stimuli)
    # The step moves first, so that a second post of the same answer creates no trials.
    step_advance(participant, expected=expected, to=SCREEN_STATES[screen])
    ScreenTrial.objects.bulk_create(
        ScreenTrial(participant=participant, screen=screen, position=position, stimulus=stimulus)
        for position, stimulus in enumerate(stimuli, start=1)
    )


@transaction.atomic
def participant_calibrated(*, participant: Participant) -> None:
    """Move on from the level calibration to the participant's first headphone test."""
    step_expect(participant, State.CALIBRATION)
    screens = SCREENS_OF[participant.headphone_screen]
    settings = SurveySettings.objects.get(study=participant.study)
    _screen_begin(
        participant=participant, settings=settings, screen=screens[0], expected=State.CALIBRATION
    )


def screen_of_state(state: str) -> str | None:
    """Return the headphone test a participant at state is taking (None at any other step)."""
    return next((screen for screen, s in SCREEN_STATES.items() if s == state), None)


def _screened_out_code(participant: Participant, settings: SurveySettings) -> str:
    """Return the Prolific code a participant who failed the screening leaves with."""
    if participant.platform != Participant.Platform.PROLIFIC:
        return ""
    if settings.screen_fail == SurveySettings.ScreenFail.SCREEN_OUT:
        return settings.prolific_code_screened_out
    return settings.prolific_code_excluded or settings.prolific_code_valid


@transaction.atomic
def screen_answer(*, participant: Participant, position: int, answer: int) -> ScreenTrial:
    """Store one trial's answer the moment it is given; after the last, pass or screen out.

    A participant who passes goes on to the next test or is assigned a cell; one who fails is
    screened out with a code of their own and never holds or fills a place.
    """
    state = participant.state
    screen = screen_of_state(state)
    if screen is None:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    if answer not in ANSWERS:
        raise StepError("Choose the first, second or third sound.")
    trials = list(
        participant.screen_trials.filter(screen=screen)
        .select_related("stimulus")
        .order_by("position")
    )
    current = next((trial for trial in trials if trial.answer is None), None)
    if current is None or position < current.position:
        raise StepError("This trial was already answered; nothing was changed.", current=True)
    if position > current.position:
        raise StepError("This trial is not open yet; nothing was changed.", current=True)
    now = timezone.now()
    start = trials[position - 2].answered_at if position > 1 else participant.step_started_at
    taken = seconds_since(start, now)
    if taken + CLOCK_TOLERANCE_SECONDS < current.stimulus.seconds * LISTEN_FRACTION:
        raise StepError("Please listen to all three sounds before you answer.")
    correct = answer == current.stimulus.answer
    stored = ScreenTrial.objects.filter(pk=current.pk, answer__isnull=True).update(
        answer=answer, correct=correct, answered_at=now, seconds_taken=round(taken, 3)
    )
    if stored != 1:
        raise StepError("This trial was already answered; nothing was changed.", current=True)
    current.answer, current.correct, current.answered_at = answer, correct, now
    current.seconds_taken = round(taken, 3)
    if position < len(trials):
        return current
    settings = SurveySettings.objects.get(study=participant.study)
    score = sum(1 for trial in trials if trial.correct)
    # A participant keeps the trials they were given, should the setting shrink meanwhile.
    if score < min(settings.screen_pass_mark, len(trials)):
        step_advance(
            participant,
            expected=state,
            to=State.SCREENED_OUT,
            completion_code=completion_codes(1)[0],
            prolific_code=_screened_out_code(participant, settings),
            now=now,
        )
        return current
    screens = SCREENS_OF[participant.headphone_screen]
    following = screens[screens.index(screen) + 1 :] if screen in screens else ()
    if following:
        _screen_begin(
            participant=participant, settings=settings, screen=following[0], expected=state
        )
    else:
        cell_assign(participant=participant, settings=settings, expected=state)
    return current
