"""Writes of a participant's way through the study: join, consent, the steps, and completion."""

import random

from django.db import IntegrityError, transaction
from django.db.models import F
from django.utils import timezone

from studies.models import Study
from survey.audio import AUDIO_CHECK_WORDS
from survey.entry import Entry
from survey.errors import NotOpen, StepError
from survey.models import DeclineCount, Event, Participant, State, SurveyItems, SurveySettings
from survey.selectors.participants import entry_ready_check, entry_repeat_check, participant_seed
from survey.selectors.steps import attention_options
from survey.services.codes import completion_codes
from survey.services.consent import ConsentChanged, consent_sha256, consent_version_current
from survey.services.screening import SCREENING_STEPS, screening_or_assign
from survey.services.settings import settings_of
from survey.services.steps import (
    CLOCK_TOLERANCE_SECONDS,
    LISTEN_FRACTION,
    seconds_since,
    step_advance,
    step_expect,
)

MAX_AUDIO_CHECK_ATTEMPTS = 5


def _create(*, study: Study, entry: Entry, token: str) -> Participant:
    """Create the participant row, or return the row a racing identical entry just created."""
    now = timezone.now()
    try:
        with transaction.atomic():
            return Participant.objects.create(
                study=study,
                token=token,
                platform=entry.platform,
                worker_id=entry.worker_id,
                platform_study_id=entry.platform_study_id,
                platform_session_id=entry.platform_session_id,
                assignment_id=entry.assignment_id,
                hit_id=entry.hit_id,
                turk_submit_to=entry.turk_submit_to,
                is_test=entry.is_test,
                step_started_at=now,
                step_times={State.CONSENT: now.isoformat()},
            )
    except IntegrityError:
        # A double click posts the same token twice; the same worker in two tabs posts the
        # same worker id: either way the first row is the participation.
        existing = Participant.objects.filter(study=study, token=token).first()
        if existing is None and entry.worker_id:
            existing = Participant.objects.filter(
                study=study, platform=entry.platform, worker_id=entry.worker_id
            ).first()
        if existing is None:
            raise
        return existing


def _refuse_not_live(*, study: Study, entry: Entry) -> None:
    """Refuse a newcomer to a draft or closed study; a researcher's test run may enter a draft."""
    # Read afresh: the consent page may have been shown before the study was closed.
    status = Study.objects.filter(pk=study.pk).order_by().values_list("status", flat=True).first()
    if status != Study.LIVE and not entry.is_test:
        raise NotOpen(status or Study.CLOSED)


@transaction.atomic
def participant_join(*, study: Study, entry: Entry, token: str) -> Participant:
    """Register a consenting participant and assign a cell, or return their existing participation."""
    existing = entry_repeat_check(study=study, entry=entry)
    if existing is not None:
        # Whoever started before the study closed may finish: closing loses no one's work.
        return existing
    _refuse_not_live(study=study, entry=entry)
    entry_ready_check(study=study, entry=entry)
    if not hasattr(study, "scene"):
        raise StepError("This study is not open yet. Please try again later.")
    if entry.consent_sha256 and entry.consent_sha256 != consent_sha256(study.consent_text):
        raise ConsentChanged()
    participant = _create(study=study, entry=entry, token=token)
    if participant.state != State.CONSENT:
        return participant
    return _consent(participant)


@transaction.atomic
def decline_record(*, study: Study) -> None:
    """Count a declined consent; nothing else about the person is stored."""
    counter, _ = DeclineCount.objects.get_or_create(study=study)
    DeclineCount.objects.filter(pk=counter.pk).update(count=F("count") + 1)


def _consent(participant: Participant) -> Participant:
    """Record consent and move on to the audio check or, without it, assign a cell."""
    step_expect(participant, State.CONSENT)
    settings = settings_of(participant.study)
    now = timezone.now()
    version = consent_version_current(study=participant.study)
    # The screening given at consent stays the participant's, whatever the setting says later.
    screen = settings.headphone_screen
    if settings.audio_check:
        word = random.Random(participant_seed(participant, "audio-check")).choice(AUDIO_CHECK_WORDS)
        step_advance(
            participant,
            expected=State.CONSENT,
            to=State.AUDIO_CHECK,
            consent_at=now,
            consent_version=version,
            audio_check_word=word,
            headphone_screen=screen,
            now=now,
        )
        return participant
    screening_or_assign(
        participant=participant,
        settings=settings,
        expected=State.CONSENT,
        consent_at=now,
        consent_version=version,
        headphone_screen=screen,
    )
    return participant


@transaction.atomic
def participant_audio_check(*, participant: Participant, word: str) -> bool:
    """Check the word the participant heard; assign a cell when it is right."""
    step_expect(participant, State.AUDIO_CHECK)
    if word not in AUDIO_CHECK_WORDS:
        raise StepError("Choose one of the four words.")
    if participant.audio_check_attempts >= MAX_AUDIO_CHECK_ATTEMPTS:
        raise StepError(
            "The word was not recognised after several tries. Please check that your sound is "
            "on and try again on a device with working audio."
        )
    if word != participant.audio_check_word:
        Participant.objects.filter(pk=participant.pk, state=State.AUDIO_CHECK).update(
            audio_check_attempts=F("audio_check_attempts") + 1
        )
        participant.audio_check_attempts += 1
        return False
    settings = settings_of(participant.study)
    screening_or_assign(participant=participant, settings=settings, expected=State.AUDIO_CHECK)
    return True


@transaction.atomic
def participant_memorised(*, participant: Participant) -> None:
    """Move on from the labelled scene once it was shown for the study's minimum time."""
    step_expect(participant, State.MEMORISE)
    settings = settings_of(participant.study)
    now = timezone.now()
    shown = seconds_since(participant.step_started_at, now)
    if shown + CLOCK_TOLERANCE_SECONDS < settings.memorise_seconds:
        raise StepError(
            f"Please look at the scene for at least {settings.memorise_seconds} seconds "
            "before you continue."
        )
    step_advance(participant, expected=State.MEMORISE, to=State.LISTEN, now=now)


@transaction.atomic
def participant_listened(*, participant: Participant) -> None:
    """Move on to the questions once the recording could have been played to its end."""
    step_expect(participant, State.LISTEN)
    now = timezone.now()
    needed = participant.cell.audio_seconds * LISTEN_FRACTION
    if seconds_since(participant.step_started_at, now) + CLOCK_TOLERANCE_SECONDS < needed:
        raise StepError("The recording has not finished yet; please listen to it to the end.")
    # Rating alone skips the status questions; the participant rates right after listening.
    rating_only = settings_of(participant.study).items == SurveyItems.RATING
    to = State.RATING if rating_only and participant.rating_source else State.QUESTIONS
    step_advance(participant, expected=State.LISTEN, to=to, now=now)


# The steps whose audio may fail to play, so that the participant may end the study there.
AUDIO_STEPS = (*SCREENING_STEPS, State.LISTEN)


@transaction.atomic
def participant_technical_problem(
    *, participant: Participant, utterance: int | None = None, client_ms: float = 0.0
) -> Participant:
    """End a participation whose audio cannot be played, free its reservation and log it.

    Only the sound check and the listen step can be left this way. The participant is never
    counted; they get a completion code of their own, and on Prolific the study's
    technical-problem code.
    """
    step = participant.state
    if step not in AUDIO_STEPS:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    if step in SCREENING_STEPS:
        # The sound check and the headphone screening come before any cell is assigned.
        if utterance is not None:
            raise StepError("The sound check plays no utterance.")
    elif utterance is not None and not 1 <= utterance <= participant.cell.prefix:
        raise StepError(f"The utterance must be between 1 and {participant.cell.prefix}.")
    now = timezone.now()
    step_advance(
        participant,
        expected=step,
        to=State.TECHNICAL_PROBLEM,
        reserved_until=None,
        completion_code=completion_codes(1)[0],
        prolific_code=_prolific_code(participant, settings_of(participant.study), technical=True),
        now=now,
    )
    Event.objects.create(
        participant=participant,
        step=step,
        kind=Event.Kind.TECHNICAL,
        utterance=utterance,
        client_ms=client_ms,
        server_at=now,
    )
    return participant


@transaction.atomic
def participant_attention(*, participant: Participant, choice: int) -> bool:
    """Record whether the participant recognised the scene; a failure only excludes them."""
    step_expect(participant, State.ATTENTION)
    options = attention_options(participant)
    if not 0 <= choice < len(options):
        raise StepError("Choose one of the pictures.")
    passed = options[choice] is None
    step_advance(
        participant, expected=State.ATTENTION, to=State.DEMOGRAPHICS, attention_passed=passed
    )
    return passed


def _prolific_code(
    participant: Participant, settings: SurveySettings, *, technical: bool = False
) -> str:
    """Return the study's Prolific code for how the participation ended ('' off Prolific)."""
    if participant.platform != Participant.Platform.PROLIFIC:
        return ""
    if technical:
        return settings.prolific_code_technical
    if participant.attention_passed:
        return settings.prolific_code_valid
    return settings.prolific_code_excluded or settings.prolific_code_valid


def demographics_problems(*, age: int, gender: str, native_language: str) -> list[str]:
    """Return what is wrong with a participant's demographics (empty when they are valid)."""
    problems = []
    if not 18 <= age <= 100:
        problems.append("Age must be between 18 and 100.")
    if gender not in Participant.Gender.values:
        problems.append("Choose one of the gender options.")
    if not native_language.strip():
        problems.append("Enter your native language.")
    return problems


@transaction.atomic
def participant_demographics(
    *, participant: Participant, age: int, gender: str, native_language: str
) -> Participant:
    """Store the demographics and complete the participation with a unique completion code.

    A Prolific participant's code for Prolific is stored too, so every later visit shows it.
    """
    step_expect(participant, State.DEMOGRAPHICS)
    problems = demographics_problems(age=age, gender=gender, native_language=native_language)
    if problems:
        raise StepError(" ".join(problems))
    now = timezone.now()
    step_advance(
        participant,
        expected=State.DEMOGRAPHICS,
        to=State.COMPLETED,
        age=age,
        gender=gender,
        native_language=native_language.strip(),
        completion_code=completion_codes(1)[0],
        prolific_code=_prolific_code(participant, settings_of(participant.study)),
        completed_at=now,
        now=now,
    )
    return participant
