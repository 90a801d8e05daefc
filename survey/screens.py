"""Reads of the headphone screening: its stored sounds, a participant's trials and the counts."""

import wave
from collections import defaultdict
from typing import Any

from django.core.files.storage import default_storage
from django.db.models import Count, Q

from studies.models import Study
from survey import headphones
from survey.models import (
    SCREENS_OF,
    Participant,
    Screen,
    ScreenStimulus,
    ScreenTrial,
    State,
    SurveySettings,
)

# How far a stored sound's length may stray from the length it was stored with, in seconds.
DURATION_TOLERANCE = 0.01
TRIAL_FIELDS = ("answer", "correct", "seconds")


def wanted_stimuli(settings: SurveySettings) -> list[tuple[str, int]]:
    """Return the (screen, index) of every sound the setting's screening plays."""
    screens = SCREENS_OF[settings.headphone_screen]
    if not screens:
        return []
    return [
        (Screen.CALIBRATION, 0),
        *((screen, i) for screen in screens for i in range(settings.screen_trials)),
    ]


def stimulus_problem(stimulus: ScreenStimulus) -> str | None:
    """Return why a stored sound cannot be played (None when it decodes as stored)."""
    name = stimulus.audio.name
    if not name or not default_storage.exists(name):
        return "a file is missing"
    try:
        with default_storage.open(name, "rb") as stored, wave.open(stored, "rb") as source:
            frames, rate = source.getnframes(), source.getframerate()
            good = source.getnchannels() == 2 and source.getsampwidth() == 2
            # The first samples must be there to read, not only the header that counts them.
            good = good and len(source.readframes(min(frames, 4096))) == min(frames, 4096) * 4
    except (OSError, EOFError, wave.Error):
        return "a file does not decode as WAV"
    if not good or not rate:
        return "a file is not 16-bit stereo WAV"
    if abs(frames / rate - stimulus.seconds) > DURATION_TOLERANCE:
        return "a file is shorter or longer than it was made"
    return None


def screen_files_problems(*, study: Study, settings: SurveySettings) -> list[str]:
    """Return what keeps the study's headphone screening from playing (empty when it is ready)."""
    wanted = wanted_stimuli(settings)
    if not wanted:
        return []
    stored = {
        (s.screen, s.index): s
        for s in ScreenStimulus.objects.filter(study=study)
        if (s.screen, s.index) in set(wanted)
    }
    problems = []
    absent = len(wanted) - len(stored)
    if absent:
        problems.append(f"{absent} of its {len(wanted)} sounds were never made")
    found = [problem for s in stored.values() if (problem := stimulus_problem(s))]
    problems += sorted(set(found))
    return problems


def calibration_stimulus(study: Study) -> ScreenStimulus | None:
    """Return the study's stored calibration sound, if it was made."""
    return ScreenStimulus.objects.filter(study=study, screen=Screen.CALIBRATION, index=0).first()


def trials_of(participant: Participant, screen: str) -> list[ScreenTrial]:
    """Return the participant's trials of one headphone test, in the order they hear them."""
    return list(
        participant.screen_trials.filter(screen=screen)
        .select_related("stimulus")
        .order_by("position")
    )


def screen_outcomes(*, study: Study) -> dict[str, dict[str, int]]:
    """Return per headphone test how many participants (no test runs) passed and failed it.

    A participant screened out failed the last test they took; every test they finished
    before it, and every finished test of anyone else, was passed.
    """
    rows = (
        ScreenTrial.objects.filter(participant__study=study, participant__is_test=False)
        .values("participant", "participant__state", "screen")
        .annotate(
            total=Count("pk"),
            answered=Count("pk", filter=Q(answer__isnull=False)),
        )
    )
    finished: dict[int, list[str]] = defaultdict(list)
    states: dict[int, str] = {}
    for row in rows:
        states[row["participant"]] = row["participant__state"]
        if row["answered"] == row["total"]:
            finished[row["participant"]].append(row["screen"])
    order = [Screen.ANTIPHASE, Screen.HUGGINS]
    outcomes = {screen: {"passed": 0, "failed": 0} for screen in order}
    for participant, screens in finished.items():
        screens.sort(key=order.index)
        for screen in screens:
            failed = screen == screens[-1] and states[participant] == State.SCREENED_OUT
            outcomes[screen]["failed" if failed else "passed"] += 1
    return outcomes


def screen_columns(*, study: Study, settings: SurveySettings) -> list[str]:
    """Return participants.csv's screening columns: each trial's answer, correctness and time."""
    positions = dict.fromkeys(SCREENS_OF[settings.headphone_screen], settings.screen_trials)
    taken = (
        ScreenTrial.objects.filter(participant__study=study)
        .values("screen")
        .annotate(last=Count("position", distinct=True))
    )
    for row in taken:
        positions[row["screen"]] = max(positions.get(row["screen"], 0), row["last"])
    columns = []
    for screen in (Screen.ANTIPHASE, Screen.HUGGINS):
        if screen in positions:
            columns.append(f"{screen}_score")
            for k in range(1, positions[screen] + 1):
                columns += [f"{screen}_{k}_{field}" for field in TRIAL_FIELDS]
    return columns


def screen_cells(*, participants: list[Participant]) -> dict[int, dict[str, Any]]:
    """Return per participant id the screening columns of their row in participants.csv."""
    cells: dict[int, dict[str, Any]] = defaultdict(dict)
    trials = ScreenTrial.objects.filter(participant__in=participants).order_by(
        "participant", "screen", "position"
    )
    scores: dict[tuple[int, str], int] = defaultdict(int)
    for trial in trials.values_list(
        "participant", "screen", "position", "answer", "correct", "seconds_taken"
    ):
        participant, screen, position, answer, correct, seconds = trial
        prefix = f"{screen}_{position}_"
        cells[participant][f"{prefix}answer"] = answer if answer is not None else ""
        cells[participant][f"{prefix}correct"] = correct if correct is not None else ""
        cells[participant][f"{prefix}seconds"] = seconds if seconds is not None else ""
        scores[participant, screen] += 1 if correct else 0
    for (participant, screen), score in scores.items():
        cells[participant][f"{screen}_score"] = score
    return cells


def trial_page(trial: ScreenTrial) -> dict[str, Any]:
    """Return what a trial's page needs of the sounds: its length and when each interval starts."""
    return {
        "seconds": trial.stimulus.seconds,
        "starts": headphones.interval_starts(),
        "length": headphones.ANTIPHASE_TONE_SECONDS,
    }
