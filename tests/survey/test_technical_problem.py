"""The listen step's way out when the audio cannot play: the "technical problem" exit."""

import csv
import io
import re

import pytest
from django.test import Client
from django.urls import reverse
from django.utils import timezone

from survey.entry import Entry
from survey.errors import StepError
from survey.models import Event, Participant, State
from survey.selectors.dashboard import cell_loads, cell_table, dashboard
from survey.selectors.exports import responses_rows
from survey.services.participants import participant_join, participant_technical_problem
from tests.survey.factories import SurveySettingsFactory, Walker, backdate, prolific_codes
from tests.survey.test_assignment import join

pytestmark = pytest.mark.django_db

PROLIFIC = "?PROLIFIC_PID=techpid&STUDY_ID=st1&SESSION_ID=se1"
MTURK = "?workerId=A1TECH&assignmentId=ASG1&hitId=HIT1&turkSubmitTo=https://workersandbox.mturk.com"


def at_listen(study, query: str = "", client: Client | None = None) -> Walker:
    walker = Walker(study, client)
    assert walker.consent(query).status_code == 302
    assert walker.memorise().status_code == 302
    assert walker.refresh().state == State.LISTEN
    return walker


def leave(walker: Walker, **data):
    return walker.client.post(walker.url("technical-problem"), {"utterance": 1, "t": 5400, **data})


def test_listen_page_offers_a_retry_and_a_csrf_protected_way_out(demo_study):
    walker = at_listen(demo_study)
    page = walker.client.get(walker.url("listen")).content.decode()
    assert "data-retry" in page and "Try again" in page
    assert f'action="{walker.url("technical-problem")}"' in page
    form = page.split("data-problem-exit", 1)[1].split("</form>", 1)[0]
    assert 'name="csrfmiddlewaretoken"' in form
    assert 'data-stall-seconds="15"' in page


def test_the_exit_ends_the_participation_and_logs_it(demo_study):
    walker = at_listen(demo_study)
    response = leave(walker)
    assert response.status_code == 302 and response["Location"] == walker.url("problem-end")
    participant = walker.refresh()
    assert participant.state == State.TECHNICAL_PROBLEM
    assert participant.reserved_until is None
    assert participant.completion_code.startswith("GV")
    assert participant.prolific_code == ""
    assert State.TECHNICAL_PROBLEM in participant.step_times
    event = Event.objects.get(participant=participant)
    assert (event.step, event.kind, event.utterance, event.client_ms) == (
        "listen",
        "technical",
        1,
        5400,
    )
    page = walker.client.get(walker.url("problem-end")).content.decode()
    assert "could not be played" in page and participant.completion_code in page
    # Every other step now leads to the end page, and a reload shows the same code.
    assert walker.client.get(walker.url("listen"))["Location"] == walker.url("problem-end")
    assert walker.entry_page()["Location"] == walker.url("problem-end")
    assert (
        participant.completion_code in walker.client.get(walker.url("problem-end")).content.decode()
    )


def test_the_exit_needs_the_pages_csrf_token(demo_study):
    walker = at_listen(demo_study)
    strict = Client(enforce_csrf_checks=True)
    strict.cookies = walker.client.cookies
    url = walker.url("technical-problem")
    assert strict.post(url, {"utterance": 1}).status_code == 403
    assert walker.refresh().state == State.LISTEN
    assert not Event.objects.exists()
    page = strict.get(walker.url("listen")).content.decode()
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)
    response = strict.post(url, {"utterance": 1, "csrfmiddlewaretoken": token})
    assert response.status_code == 302
    assert walker.refresh().state == State.TECHNICAL_PROBLEM


def test_the_exit_is_a_post(demo_study):
    walker = at_listen(demo_study)
    assert walker.client.get(walker.url("technical-problem")).status_code == 405
    assert walker.refresh().state == State.LISTEN


def at_audio_check(study, query: str = "") -> Walker:
    prolific_codes(study, audio_check=True)
    walker = Walker(study)
    assert walker.consent(query).status_code == 302
    assert walker.refresh().state == State.AUDIO_CHECK
    return walker


def test_the_sound_check_offers_the_same_way_out(demo_study):
    walker = at_audio_check(demo_study)
    page = walker.client.get(walker.url("audio-check")).content.decode()
    assert page.count("data-problem-exit") == 1
    assert f'action="{walker.url("technical-problem")}"' in page
    assert "The recording does not play: end the study" in page


def test_the_exit_at_the_sound_check_ends_a_participation_never_assigned(demo_study):
    walker = at_audio_check(demo_study, PROLIFIC)
    response = walker.client.post(walker.url("technical-problem"), {"utterance": "", "t": 900})
    assert response.status_code == 302
    assert response["Location"] == "https://app.prolific.com/submissions/complete?cc=C0TECH"
    participant = walker.refresh()
    assert participant.state == State.TECHNICAL_PROBLEM and participant.cell is None
    assert participant.prolific_code == "C0TECH" and participant.completion_code
    event = Event.objects.get(participant=participant)
    assert (event.step, event.kind, event.utterance) == (State.AUDIO_CHECK, "technical", None)
    # The code is shown again on the end page, after Back or a refresh.
    page = walker.client.get(walker.url("audio-check"), follow=True).content.decode()
    assert "C0TECH" in page and "data-technical-problem" in page


def test_the_sound_check_exit_refuses_an_utterance(demo_study):
    walker = at_audio_check(demo_study)
    response = leave(walker)
    assert response.status_code == 400
    assert "The sound check plays no utterance." in response.content.decode()
    assert walker.refresh().state == State.AUDIO_CHECK and not Event.objects.exists()


def test_after_the_last_wrong_word_the_sound_check_offers_only_the_way_out(demo_study):
    from survey.services.participants import MAX_AUDIO_CHECK_ATTEMPTS

    walker = at_audio_check(demo_study)
    wrong = next(w for w in ["apple", "river"] if w != walker.participant.audio_check_word)
    for _ in range(MAX_AUDIO_CHECK_ATTEMPTS):
        page = walker.client.post(walker.url("audio-check"), {"word": wrong}).content.decode()
    assert "not recognised after several tries" in page
    assert 'name="word"' not in page and "data-play-word" not in page
    exit_form = page.split("data-problem-exit", 1)[1].split(">", 1)[0]
    assert "hidden" not in exit_form
    assert walker.client.post(walker.url("technical-problem"), {"t": 1}).status_code == 302
    assert walker.refresh().state == State.TECHNICAL_PROBLEM


@pytest.mark.parametrize("step", ["memorise"])
def test_the_exit_is_refused_before_the_listen_step(demo_study, step):
    SurveySettingsFactory(study=demo_study, audio_check=step == "audio_check")
    walker = Walker(demo_study)
    walker.consent()
    assert walker.refresh().state == step
    response = leave(walker)
    assert response.status_code == 400
    assert "not open yet" in response.content.decode()
    participant = walker.refresh()
    assert participant.state == step and participant.completion_code is None
    assert not Event.objects.exists()
    with pytest.raises(StepError):
        participant_technical_problem(participant=participant)


@pytest.mark.parametrize("answered", ["one question", "both questions", "completed"])
def test_the_exit_is_refused_after_an_answer(demo_study, answered):
    walker = at_listen(demo_study)
    walker.listen()
    first = "q1" if walker.refresh().question_order == "q1-first" else "q2"
    if answered == "one question":
        assert walker.answer(first, ["tube-1"]).status_code == 302
    else:
        walker.answer_both()
    if answered == "completed":
        walker.attention()
        walker.demographics()
    before = walker.refresh().state
    response = leave(walker)
    assert response.status_code == 400
    assert "already answered" in response.content.decode()
    participant = walker.refresh()
    assert participant.state == before
    assert not Event.objects.filter(kind="technical").exists()
    with pytest.raises(StepError):
        participant_technical_problem(participant=participant)


def test_a_repeated_exit_changes_nothing(demo_study):
    walker = at_listen(demo_study)
    leave(walker)
    code = walker.refresh().completion_code
    again = leave(walker)
    assert again.status_code == 400
    assert walker.url("problem-end") in again.content.decode()
    assert walker.refresh().completion_code == code
    assert Event.objects.filter(kind="technical").count() == 1


@pytest.mark.parametrize(
    "data", [{"utterance": 99}, {"utterance": 0}, {"t": -1}, {"t": "nan"}, {"utterance": "x"}]
)
def test_a_malformed_exit_is_refused(demo_study, data):
    walker = at_listen(demo_study)
    response = leave(walker, **data)
    assert response.status_code == 400
    assert walker.refresh().state == State.LISTEN
    assert not Event.objects.exists()


def test_the_exit_works_without_the_optional_fields(demo_study):
    walker = at_listen(demo_study)
    assert walker.client.post(walker.url("technical-problem")).status_code == 302
    event = Event.objects.get()
    assert event.utterance is None and event.client_ms == 0


def test_a_technical_problem_is_never_counted_and_frees_its_reservation(demo_study):
    # Sixteen arrivals hold one reservation in each of the sixteen cells.
    participants = join(demo_study, 16)
    assert len({p.cell_id for p in participants}) == 16
    stuck = participants[0]
    Participant.objects.filter(pk=stuck.pk).update(state=State.LISTEN)
    stuck.refresh_from_db()
    participant_technical_problem(participant=stuck)
    freed = stuck.cell_id
    loads = cell_loads(study=demo_study, now=timezone.now())
    assert freed not in loads and len(loads) == 15
    rows = {row["cell"].pk: row for row in cell_table(study=demo_study)}
    assert rows[freed]["technical"] == 1
    assert (rows[freed]["in_progress"], rows[freed]["expired"], rows[freed]["valid"]) == (0, 0, 0)
    assert sum(row["in_progress"] for row in rows.values()) == 15
    # The next arrival takes the freed cell, the only one without a reservation.
    newcomer = participant_join(
        study=demo_study, entry=Entry(platform="direct"), token="after-the-problem"
    )
    assert newcomer.cell_id == freed
    assert cell_loads(study=demo_study, now=timezone.now())[freed] == 1


def test_a_technical_problem_is_not_in_responses_csv_but_in_participants_csv(
    demo_study, client, researcher
):
    walker = at_listen(demo_study)
    leave(walker)
    assert responses_rows(study=demo_study) == []
    client.force_login(researcher)
    wide = client.get(reverse("survey:export", args=[demo_study.slug, "participants"]))
    row = next(csv.DictReader(io.StringIO(wide.content.decode())))
    assert row["state"] == "technical_problem" and row["entered_technical_problem"]
    events = client.get(reverse("survey:export", args=[demo_study.slug, "events"]))
    assert ",listen,technical," in events.content.decode()


def test_the_dashboard_counts_technical_problems(demo_study, client, researcher):
    prolific_codes(demo_study)
    leave(at_listen(demo_study))
    leave(at_listen(demo_study, MTURK))
    test_run = at_listen(demo_study)
    Participant.objects.filter(pk=test_run.participant.pk).update(is_test=True)
    leave(test_run)
    data = dashboard(study=demo_study)
    assert data["totals"]["technical"] == 2
    assert data["totals"]["in_progress"] == 0
    assert ("Technical problem (the recording could not be played)", 2) in data["exclusion_reasons"]
    client.force_login(researcher)
    fragment = client.get(reverse("survey:dashboard", args=[demo_study.slug]) + "?fragment=1")
    assert "Technical problems" in fragment.content.decode()
    assert fragment.context["data"]["totals"]["technical"] == 2


def test_prolific_goes_back_with_the_technical_problem_code(demo_study):
    prolific_codes(demo_study)
    walker = at_listen(demo_study, PROLIFIC)
    response = leave(walker)
    assert response["Location"] == "https://app.prolific.com/submissions/complete?cc=C0TECH"
    participant = walker.refresh()
    assert participant.prolific_code == "C0TECH"
    # Coming back (refresh, the cookie, the Prolific link on another device) shows that code.
    page = walker.client.get(walker.url("problem-end")).content.decode()
    assert "cc=C0TECH" in page and "C0TECH</strong>" in page
    assert participant.completion_code not in page
    assert walker.entry_page(PROLIFIC)["Location"] == walker.url("problem-end")
    elsewhere = Walker(demo_study).entry_page(PROLIFIC)
    assert elsewhere["Location"] == walker.url("problem-end")
    assert Participant.objects.count() == 1


def test_prolific_without_a_technical_code_is_asked_to_return_the_study(demo_study):
    prolific_codes(demo_study, prolific_code_technical="")
    walker = at_listen(demo_study, PROLIFIC)
    response = leave(walker)
    assert response["Location"] == walker.url("problem-end")
    page = walker.client.get(walker.url("problem-end")).content.decode()
    assert "return the study on Prolific" in page
    assert "data-completion-code" not in page and "C0VALID" not in page
    warnings = dashboard(study=demo_study)["warnings"]
    assert warnings and "technical problem" in warnings[0]


def test_mturk_workers_submit_the_hit_after_a_technical_problem(demo_study):
    walker = at_listen(demo_study, MTURK)
    leave(walker)
    page = walker.client.get(walker.url("problem-end")).content.decode()
    assert 'action="https://workersandbox.mturk.com/mturk/externalSubmit"' in page
    assert 'name="assignmentId" value="ASG1"' in page
    assert 'name="technicalProblem" value="true"' in page
    assert walker.refresh().completion_code in page


def test_listen_post_after_a_technical_problem_is_refused(demo_study):
    walker = at_listen(demo_study)
    leave(walker)
    backdate(walker.participant)
    response = walker.client.post(walker.url("listen"))
    assert response.status_code == 400
    assert walker.refresh().state == State.TECHNICAL_PROBLEM


def test_a_page_left_open_after_the_exit_stores_no_more_events(demo_study):
    walker = at_listen(demo_study)
    leave(walker)
    response = walker.client.post(
        walker.url("events"),
        '{"events": [{"kind": "hidden", "t": 6000}]}',
        content_type="application/json",
    )
    assert response.status_code in (400, 409)
    assert "finished" in response.content.decode()
    assert not Event.objects.filter(kind="hidden").exists()
