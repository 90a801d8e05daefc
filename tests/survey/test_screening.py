"""The headphone screening: calibration, both tests, their answers, outcomes, files and exports."""

import csv
import io
import re
from datetime import timedelta

import pytest
from django.core.files.storage import default_storage
from django.db import IntegrityError, transaction
from django.db.models import F
from django.test import Client
from django.urls import reverse

from studies.readiness import study_readiness
from studies.study_services import study_duplicate
from survey import exports
from survey.headphones import wav_signal
from survey.models import (
    SCREENS_OF,
    Participant,
    Screen,
    ScreenStimulus,
    ScreenTrial,
    State,
    SurveySettings,
)
from survey.screens import screen_files_problems
from survey.selectors.dashboard import cell_loads, cell_table, dashboard
from survey.selectors.steps import participant_progress
from survey.services.cells import survey_settings_update
from tests.survey.factories import SurveySettingsFactory, Walker, prolific_codes

pytestmark = pytest.mark.django_db

PROLIFIC = "?PROLIFIC_PID=screenpid&STUDY_ID=st1&SESSION_ID=se1"


def screened(study, headphone_screen: str = "both", **fields) -> SurveySettings:
    """Turn the study's headphone screening on through the settings service, which makes its sounds."""
    SurveySettingsFactory(study=study)
    settings = survey_settings_update(study=study, headphone_screen=headphone_screen, **fields)
    study.refresh_from_db()
    return settings


def rewind(participant: Participant, seconds: float = 60) -> None:
    """Pretend the participant's current trial started seconds ago (its sound has been heard)."""
    Participant.objects.filter(pk=participant.pk).update(
        step_started_at=F("step_started_at") - timedelta(seconds=seconds)
    )
    ScreenTrial.objects.filter(participant=participant, answered_at__isnull=False).update(
        answered_at=F("answered_at") - timedelta(seconds=seconds)
    )


def current_trial(walker: Walker) -> ScreenTrial:
    participant = walker.refresh()
    screen = {State.SCREEN_ANTIPHASE: Screen.ANTIPHASE, State.SCREEN_HUGGINS: Screen.HUGGINS}[
        participant.state
    ]
    return (
        ScreenTrial.objects.filter(participant=participant, screen=screen, answer__isnull=True)
        .select_related("stimulus")
        .order_by("position")
        .first()
    )


def answer(walker: Walker, *, right: bool = True, wait: bool = True):
    trial = current_trial(walker)
    if wait:
        rewind(walker.participant)
    given = trial.stimulus.answer if right else trial.stimulus.answer % 3 + 1
    return walker.client.post(walker.url("screen"), {"trial": trial.position, "answer": given})


def take_screen(walker: Walker, wrong: int = 0) -> None:
    """Answer the current test's six trials, the first `wrong` of them wrongly."""
    for i in range(6):
        assert answer(walker, right=i >= wrong).status_code == 302


def progress(page: str) -> str:
    """Return the page's progress line as a participant reads it ("Step k of n: name")."""
    line = re.search(r"<p class=\"survey-progress\".*?</p>", page, re.S).group(0)
    return " ".join(re.sub(r"<[^>]+>", "", line).split()).replace(" :", ":")


def at_calibration(study, query: str = "") -> Walker:
    walker = Walker(study)
    assert walker.consent(query).status_code == 302
    assert walker.refresh().state == State.CALIBRATION
    return walker


def test_switching_a_test_on_makes_its_sounds_with_names_that_tell_nothing(demo_study):
    screened(demo_study, "antiphase")
    stimuli = list(ScreenStimulus.objects.filter(study=demo_study))
    assert sorted((s.screen, s.index) for s in stimuli) == [("antiphase", i) for i in range(6)] + [
        ("calibration", 0)
    ]
    trials = [s for s in stimuli if s.screen == Screen.ANTIPHASE]
    assert sorted(s.answer for s in trials) == [1, 1, 2, 2, 3, 3]
    names = {s.audio.name for s in stimuli}
    assert len(names) == 7 and not any("antiphase" in n or "calibration" in n for n in names)
    signal, rate = wav_signal(default_storage.open(trials[0].audio.name).read())
    assert rate == 44100 and signal.shape[1] == 2 and len(signal) / rate == trials[0].seconds
    # Adding the second test and trials makes only what is missing; the first sounds stay.
    screened(demo_study, "both", screen_trials=9, screen_pass_mark=8)
    assert ScreenStimulus.objects.filter(study=demo_study).count() == 1 + 9 + 9
    assert {
        s.audio.name for s in ScreenStimulus.objects.filter(pk__in=[s.pk for s in stimuli])
    } == names


def test_a_screening_that_is_off_makes_no_sound(demo_study):
    screened(demo_study, "off")
    assert not ScreenStimulus.objects.filter(study=demo_study).exists()


def test_consent_leads_to_the_calibration_and_holds_no_place(demo_study):
    screened(demo_study)
    walker = at_calibration(demo_study)
    participant = walker.refresh()
    assert participant.cell is None and participant.reserved_until is None
    assert participant.headphone_screen == "both"
    assert cell_loads(study=demo_study, now=participant.created_at + timedelta(seconds=1)) == {}
    page = walker.client.get(walker.url("calibration")).content.decode()
    assert progress(page) == "Step 2 of 11: Sound level"
    assert "data-play-sound" in page and "calibration/sound/0.wav" in page


def test_the_calibration_sound_is_served_only_at_the_calibration(demo_study):
    screened(demo_study, "huggins")
    walker = at_calibration(demo_study)
    sound = walker.url("calibration-sound", "0.wav")
    response = walker.client.get(sound)
    assert response.status_code == 200 and response["Content-Type"] == "audio/wav"
    assert response["Cache-Control"] == "no-store" and "Content-Disposition" not in response
    stored = ScreenStimulus.objects.get(study=demo_study, screen=Screen.CALIBRATION)
    assert b"".join(response.streaming_content) == default_storage.open(stored.audio.name).read()
    assert walker.client.get(walker.url("calibration-sound", "1.wav")).status_code == 404
    assert walker.client.get(walker.url("calibration-sound", "0.ogg")).status_code == 404
    assert walker.client.post(walker.url("calibration")).status_code == 302
    assert walker.client.get(sound).status_code == 403


def test_each_participant_hears_the_trials_in_an_order_of_their_own_stored_at_entry(demo_study):
    screened(demo_study)
    orders = []
    for _ in range(4):
        walker = at_calibration(demo_study)
        walker.client.post(walker.url("calibration"))
        participant = walker.refresh()
        assert participant.state == State.SCREEN_ANTIPHASE
        trials = list(participant.screen_trials.order_by("position"))
        assert [t.position for t in trials] == [1, 2, 3, 4, 5, 6]
        assert len({t.stimulus_id for t in trials}) == 6
        orders.append(tuple(t.stimulus.index for t in trials))
    assert len(set(orders)) > 1


def test_passing_both_tests_assigns_a_cell(demo_study):
    screened(demo_study)
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    take_screen(walker, wrong=1)  # 5 of 6: the pass mark
    assert walker.refresh().state == State.SCREEN_HUGGINS
    page = walker.client.get(walker.url("screen")).content.decode()
    assert "contained the beep" in page and progress(page) == "Step 4 of 11: Headphone check"
    take_screen(walker)
    participant = walker.refresh()
    assert participant.state == State.MEMORISE and participant.cell is not None
    trials = list(participant.screen_trials.order_by("screen", "position"))
    assert len(trials) == 12 and all(t.answered_at and t.seconds_taken >= 59 for t in trials)
    assert sum(not t.correct for t in trials) == 1
    assert dashboard(study=demo_study)["screens"] == [
        {"screen": "Antiphase test", "key": "antiphase", "passed": 1, "failed": 0},
        {"screen": "Huggins-pitch test", "key": "huggins", "passed": 1, "failed": 0},
    ]


def test_failing_the_first_test_screens_out_with_the_screen_out_code(demo_study):
    prolific_codes(demo_study, prolific_code_screened_out="C0SCREEN")
    screened(demo_study)
    walker = at_calibration(demo_study, PROLIFIC)
    walker.client.post(walker.url("calibration"))
    take_screen(walker, wrong=2)  # 4 of 6
    participant = walker.refresh()
    assert participant.state == State.SCREENED_OUT
    assert participant.cell is None and participant.completion_code
    assert participant.prolific_code == "C0SCREEN"
    assert not participant.screen_trials.filter(screen=Screen.HUGGINS).exists()
    response = walker.client.get(walker.url("screen"))
    assert response["Location"] == walker.url("screened-out")
    page = walker.client.get(walker.url("screened-out")).content.decode()
    assert "cc=C0SCREEN" in page and "headphone check" in page
    # Never counted, never holding a place; the dashboard says why.
    assert cell_loads(study=demo_study, now=participant.last_seen_at) == {}
    assert sum(row["valid"] + row["in_progress"] for row in cell_table(study=demo_study)) == 0
    data = dashboard(study=demo_study)
    assert data["screens"][0] == {
        "screen": "Antiphase test",
        "key": "antiphase",
        "passed": 0,
        "failed": 1,
    }
    assert ("Failed the headphone test (left before the study, never counted)", 1) in data[
        "exclusion_reasons"
    ]
    # The same Prolific id coming back is shown the same end, not a second try.
    again = Walker(demo_study)
    response = again.entry_page(PROLIFIC)
    assert response.status_code == 302 and response["Location"].endswith("/screened-out/")


def test_failing_the_second_test_counts_the_first_as_passed(demo_study):
    screened(demo_study)
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    take_screen(walker)
    take_screen(walker, wrong=6)
    assert walker.refresh().state == State.SCREENED_OUT
    assert [(r["passed"], r["failed"]) for r in dashboard(study=demo_study)["screens"]] == [
        (1, 0),
        (0, 1),
    ]


def test_excluded_but_paid_leaves_with_the_excluded_code(demo_study):
    prolific_codes(demo_study)
    screened(demo_study, "huggins", screen_fail="excluded-paid")
    walker = at_calibration(demo_study, PROLIFIC)
    walker.client.post(walker.url("calibration"))
    take_screen(walker, wrong=3)
    participant = walker.refresh()
    assert participant.state == State.SCREENED_OUT and participant.prolific_code == "C0EXCL"
    page = walker.client.get(walker.url("screened-out")).content.decode()
    assert "you are paid for the time you gave" in page


@pytest.mark.parametrize(
    "bad",
    [
        {"trial": "1", "answer": "0"},
        {"trial": "1", "answer": "4"},
        {"trial": "1", "answer": "x"},
        {"trial": "1"},
        {"trial": "0", "answer": "1"},
        {"trial": "x", "answer": "1"},
        {"answer": "1"},
    ],
)
def test_an_answer_that_is_not_1_2_or_3_is_refused_and_changes_nothing(demo_study, bad):
    screened(demo_study, "antiphase")
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    rewind(walker.participant)
    response = walker.client.post(walker.url("screen"), bad)
    assert response.status_code == 400
    assert "Choose the first, second or third sound." in response.content.decode()
    assert not ScreenTrial.objects.filter(answer__isnull=False).exists()


def test_an_answer_before_the_sounds_could_be_heard_is_refused(demo_study):
    screened(demo_study, "antiphase")
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    response = answer(walker, wait=False)
    assert response.status_code == 400
    assert "Please listen to all three sounds before you answer." in response.content.decode()
    assert not ScreenTrial.objects.filter(answer__isnull=False).exists()


def test_a_double_post_or_a_stale_page_stores_the_answer_once(demo_study):
    screened(demo_study, "antiphase")
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    trial = current_trial(walker)
    rewind(walker.participant)
    data = {"trial": 1, "answer": trial.stimulus.answer}
    assert walker.client.post(walker.url("screen"), data).status_code == 302
    again = walker.client.post(
        walker.url("screen"), {"trial": 1, "answer": trial.stimulus.answer % 3 + 1}
    )
    assert again.status_code == 400
    assert "This trial was already answered; nothing was changed." in again.content.decode()
    trial.refresh_from_db()
    assert trial.correct is True
    ahead = walker.client.post(walker.url("screen"), {"trial": 3, "answer": 1})
    assert "This trial is not open yet; nothing was changed." in ahead.content.decode()
    assert ScreenTrial.objects.filter(answer__isnull=False).count() == 1
    # A reload shows the next trial; the calibration is over and leads there.
    assert "Trial 2 of 6" in walker.client.get(walker.url("screen")).content.decode()
    assert walker.client.get(walker.url("calibration"))["Location"] == walker.url("screen")
    late = walker.client.post(walker.url("calibration"))
    assert "already answered" in late.content.decode()


def test_the_trial_sound_is_the_current_trials_and_only_during_the_test(demo_study):
    screened(demo_study, "antiphase")
    walker = at_calibration(demo_study)
    assert walker.client.get(walker.url("screen-sound", 1, "0.wav")).status_code == 403
    walker.client.post(walker.url("calibration"))
    page = walker.client.get(walker.url("screen")).content.decode()
    assert walker.url("screen-sound", 1, "0.wav") in page
    trial = current_trial(walker)
    response = walker.client.get(walker.url("screen-sound", 1, "0.wav"))
    assert response.status_code == 200 and response["Cache-Control"] == "no-store"
    assert (
        b"".join(response.streaming_content)
        == default_storage.open(trial.stimulus.audio.name).read()
    )
    assert trial.stimulus.audio.name.split("/")[-1] not in page
    # Only the trial being played: the next ones are not handed out ahead.
    assert walker.client.get(walker.url("screen-sound", 2, "0.wav")).status_code == 403
    assert walker.client.get(walker.url("screen-sound", 7, "0.wav")).status_code == 403
    assert walker.client.get(walker.url("screen-sound", 1, "0.mp3")).status_code == 404


def test_the_sound_failing_at_the_calibration_ends_as_a_technical_problem(demo_study):
    prolific_codes(demo_study, prolific_code_screened_out="C0SCREEN")
    screened(demo_study)
    walker = at_calibration(demo_study, PROLIFIC)
    page = walker.client.get(walker.url("calibration")).content.decode()
    assert walker.url("technical-problem") in page
    response = walker.client.post(walker.url("technical-problem"), {"t": 100})
    assert response.status_code == 302 and "cc=C0TECH" in response["Location"]
    participant = walker.refresh()
    assert participant.state == State.TECHNICAL_PROBLEM and participant.cell is None


def test_participants_csv_has_each_trials_answer_correctness_and_time(demo_study):
    screened(demo_study)
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    take_screen(walker, wrong=2)
    stream = io.StringIO()
    exports.write(kind="participants", study=demo_study, stream=stream)
    rows = list(csv.DictReader(io.StringIO(stream.getvalue())))
    assert len(rows) == 1
    row = rows[0]
    assert row["state"] == "screened_out" and row["headphone_screen"] == "both"
    assert row["antiphase_score"] == "4"
    first = ScreenTrial.objects.get(participant=walker.participant, screen="antiphase", position=1)
    assert row["antiphase_1_answer"] == str(first.answer)
    assert row["antiphase_1_correct"] == "false"
    assert float(row["antiphase_1_seconds"]) == pytest.approx(first.seconds_taken)
    assert row["entered_calibration"] and row["entered_screen_antiphase"]
    # The test never taken has its columns, empty.
    assert row["huggins_1_answer"] == "" and "huggins_6_seconds" in row


def test_readiness_checks_that_every_sound_exists_and_decodes(demo_study):
    settings = screened(demo_study, "antiphase")
    assert screen_files_problems(study=demo_study, settings=settings) == []
    trial = ScreenStimulus.objects.filter(study=demo_study, screen=Screen.ANTIPHASE).first()
    with default_storage.open(trial.audio.name, "wb") as broken:
        broken.write(b"RIFF not a wave")
    calibration = ScreenStimulus.objects.get(study=demo_study, screen=Screen.CALIBRATION)
    default_storage.delete(calibration.audio.name)
    problems = screen_files_problems(study=demo_study, settings=settings)
    assert problems == ["a file does not decode as WAV", "a file is missing"]
    messages = [f.message for f in study_readiness(study=demo_study)]
    assert any("The headphone test is on, but its sounds are not ready" in m for m in messages)
    ScreenStimulus.objects.filter(study=demo_study, screen=Screen.ANTIPHASE, index=5).delete()
    assert "1 of its 7 sounds were never made" in screen_files_problems(
        study=demo_study, settings=settings
    )


def test_readiness_and_the_entry_need_a_screen_out_code_on_prolific(demo_study):
    prolific_codes(demo_study)
    screened(demo_study, "antiphase")
    messages = " ".join(f.message for f in study_readiness(study=demo_study))
    assert "screened out by the headphone test" in messages
    response = Walker(demo_study).entry_page(PROLIFIC)
    assert "This study is not set up yet." in response.content.decode()
    survey_settings_update(study=demo_study, prolific_code_screened_out="C0SCREEN")
    demo_study.refresh_from_db()
    assert "screened out" not in " ".join(f.message for f in study_readiness(study=demo_study))
    assert Walker(demo_study).consent(PROLIFIC).status_code == 302


def settings_post(client: Client, study, **fields):
    data = {
        "target_per_cell": "10",
        "reservation_minutes": "30",
        "memorise_seconds": "15",
        "replay_policy": "none",
        "headphone_screen": "both",
        "screen_trials": "6",
        "screen_pass_mark": "5",
        "screen_fail": "screen-out",
        "prolific_completion_url": "",
        "mturk_mode": "sandbox",
        **fields,
    }
    return client.post(reverse("survey:settings", args=[study.slug]), data)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"screen_trials": "0"}, "A headphone test has 1 to 12 trials."),
        ({"screen_trials": "13"}, "A headphone test has 1 to 12 trials."),
        ({"screen_pass_mark": "7"}, "The pass mark must be between 1 and 6."),
        ({"screen_pass_mark": "0"}, "The pass mark must be between 1 and 6."),
        ({"headphone_screen": "loud"}, "Select a valid choice."),
        ({"screen_fail": "reject"}, "Select a valid choice."),
        ({"prolific_code_screened_out": "A B"}, "A Prolific code holds only letters"),
        (
            {"prolific_code_valid": "C1", "prolific_code_screened_out": "C1"},
            "The same code as &#x27;Prolific code: completed&#x27;",
        ),
        ({"prolific_code_screened_out": "C2"}, "Set the completion code before the others."),
    ],
)
def test_bad_screening_settings_are_refused_and_change_nothing(
    demo_study, researcher, fields, message
):
    client = Client()
    client.force_login(researcher)
    response = settings_post(client, demo_study, **fields)
    assert response.status_code == 400 and message in response.content.decode()
    assert not SurveySettings.objects.filter(study=demo_study, headphone_screen="both").exists()
    assert not ScreenStimulus.objects.filter(study=demo_study).exists()


def test_the_settings_page_switches_the_screening_on_and_makes_its_sounds(demo_study, researcher):
    client = Client()
    client.force_login(researcher)
    page = client.get(reverse("survey:settings", args=[demo_study.slug])).content.decode()
    assert "Headphone screening" in page and 'name="screen_pass_mark"' in page
    assert (
        settings_post(client, demo_study, screen_trials="3", screen_pass_mark="3").status_code
        == 302
    )
    settings = SurveySettings.objects.get(study=demo_study)
    assert (settings.headphone_screen, settings.screen_trials, settings.screen_pass_mark) == (
        "both",
        3,
        3,
    )
    assert ScreenStimulus.objects.filter(study=demo_study).count() == 1 + 3 + 3


def test_the_dashboard_shows_passed_and_failed_per_test(demo_study, researcher):
    screened(demo_study, "antiphase")
    for wrong in (0, 3):
        walker = at_calibration(demo_study)
        walker.client.post(walker.url("calibration"))
        take_screen(walker, wrong=wrong)
    client = Client()
    client.force_login(researcher)
    page = client.get(reverse("survey:dashboard", args=[demo_study.slug])).content.decode()
    assert (
        'data-screen="antiphase"><td>Antiphase test</td><td class="num">1</td><td class="num">1</td>'
        in page
    )


def test_a_copied_study_gets_sounds_of_its_own(demo_study):
    screened(demo_study, "huggins", screen_trials=3, screen_pass_mark=2)
    copy = study_duplicate(study=demo_study, slug="screen-copy", title="Copy")
    settings = SurveySettings.objects.get(study=copy)
    assert (settings.headphone_screen, settings.screen_trials) == ("huggins", 3)
    assert screen_files_problems(study=copy, settings=settings) == []
    mine = set(ScreenStimulus.objects.filter(study=demo_study).values_list("audio", flat=True))
    theirs = set(ScreenStimulus.objects.filter(study=copy).values_list("audio", flat=True))
    assert len(theirs) == 4 and not mine & theirs


def test_the_database_keeps_the_pass_mark_within_the_trials(demo_study):
    SurveySettingsFactory(study=demo_study)
    for fields in ({"screen_trials": 0}, {"screen_trials": 13}, {"screen_pass_mark": 7}):
        with pytest.raises(IntegrityError), transaction.atomic():
            SurveySettings.objects.filter(study=demo_study).update(**fields)


def test_a_participant_keeps_the_screening_given_at_consent(demo_study):
    # Settings stored without the settings page: no sound was made yet.
    SurveySettingsFactory(study=demo_study, headphone_screen="antiphase")
    walker = at_calibration(demo_study)
    assert walker.client.get(walker.url("calibration-sound", "0.wav")).status_code == 200
    SurveySettings.objects.filter(study=demo_study).update(headphone_screen="off")
    assert walker.client.post(walker.url("calibration")).status_code == 302
    participant = walker.refresh()
    assert participant.state == State.SCREEN_ANTIPHASE
    assert participant.screen_trials.count() == 6
    take_screen(walker)
    assert walker.refresh().state == State.MEMORISE
    # A newcomer now goes straight to the study.
    newcomer = Walker(demo_study)
    newcomer.consent()
    assert newcomer.refresh().state == State.MEMORISE


@pytest.mark.parametrize(
    ("screen", "audio_check", "steps"),
    [
        ("antiphase", False, ["Consent", "Sound level", "Headphone check", "Look at the scene"]),
        (
            "both",
            True,
            ["Consent", "Sound check", "Sound level", "Headphone check", "Headphone check"],
        ),
        ("off", False, ["Consent", "Look at the scene"]),
    ],
)
def test_the_progress_line_counts_the_screening_given(screen, audio_check, steps):
    states = [
        State.CONSENT,
        State.AUDIO_CHECK,
        State.CALIBRATION,
        State.SCREEN_ANTIPHASE,
        State.SCREEN_HUGGINS,
        State.MEMORISE,
    ]
    shown = []
    for state in states:
        try:
            progress = participant_progress(
                state=state, audio_check=audio_check, headphone_screen=screen
            )
        except ValueError:
            continue
        shown.append(progress.name)
        assert progress.step == len(shown)
    assert shown[: len(steps)] == steps
    total = 8 + audio_check + (1 + len(SCREENS_OF[screen]) if SCREENS_OF[screen] else 0)
    assert progress.total == total
    done = participant_progress(
        state=State.SCREENED_OUT, audio_check=audio_check, headphone_screen=screen
    )
    assert (done.step, done.name) == (total, "Done")


def test_excluded_but_paid_needs_no_screen_out_code(demo_study):
    prolific_codes(demo_study)
    screened(demo_study, "both", screen_fail="excluded-paid")
    messages = " ".join(f.message for f in study_readiness(study=demo_study))
    assert "screened out" not in messages
    assert Walker(demo_study).consent(PROLIFIC).status_code == 302


def test_the_database_keeps_answers_whole_and_within_1_to_3(demo_study):
    screened(demo_study, "antiphase")
    walker = at_calibration(demo_study)
    walker.client.post(walker.url("calibration"))
    trial = ScreenTrial.objects.filter(participant=walker.participant).first()
    for fields in (
        {"answer": 4, "correct": False, "answered_at": trial.participant.created_at},
        {"answer": 1},  # an answer without its correctness and time
        {"correct": True},
    ):
        with pytest.raises(IntegrityError), transaction.atomic():
            ScreenTrial.objects.filter(pk=trial.pk).update(**fields)
    stimulus = ScreenStimulus.objects.filter(study=demo_study, screen=Screen.ANTIPHASE).first()
    with pytest.raises(IntegrityError), transaction.atomic():
        ScreenStimulus.objects.filter(pk=stimulus.pk).update(answer=0)
    with pytest.raises(IntegrityError), transaction.atomic():
        Participant.objects.filter(pk=walker.participant.pk).update(state=State.SCREENED_OUT)
