"""The participant's state machine through the pages: every step, back, refresh, replay."""

import json
import re

import pytest
from django.urls import reverse

from survey.models import Answer, DeclineCount, Event, Participant, State
from tests.survey.factories import SurveySettingsFactory, Walker, backdate, prolific_codes

pytestmark = pytest.mark.django_db

PROLIFIC = "?PROLIFIC_PID=5f0a1b2c3d&STUDY_ID=st1&SESSION_ID=se1"
MTURK = "?workerId=A1B2C3&assignmentId=ASG1&hitId=HIT1&turkSubmitTo=https://workersandbox.mturk.com"


def test_direct_link_runs_every_step_and_shows_the_code(demo_study):
    walker = Walker(demo_study)
    response = walker.complete()
    participant = walker.refresh()
    assert response["Location"] == walker.url("finish")
    page = walker.client.get(walker.url("finish"))
    assert participant.completion_code in page.content.decode()
    assert participant.platform == Participant.Platform.DIRECT
    assert participant.attention_passed is True
    assert participant.age == 30 and participant.gender == "female"
    assert set(participant.step_times) >= {
        "consent",
        "memorise",
        "listen",
        "questions",
        "attention",
        "demographics",
        "completed",
    }
    assert participant.answers.count() == 2


def test_entry_page_stores_nothing_until_consent(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    response = walker.entry_page(PROLIFIC)
    assert response.status_code == 200
    assert demo_study.consent_text[:40] in response.content.decode()
    assert Participant.objects.count() == 0


def test_entry_page_reads_the_study_with_its_readiness_in_one_query(
    demo_study, django_assert_num_queries
):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    # The study with its scene, settings and readiness, then the repeat check of the worker;
    # first the entry throttle's read and write of the address's history.
    with django_assert_num_queries(4):
        response = walker.entry_page(PROLIFIC)
    assert response.status_code == 200


def test_decline_keeps_only_a_count(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    response = walker.consent(PROLIFIC, decision="decline")
    assert response.status_code == 200
    assert "Nothing about you was stored" in response.content.decode()
    assert Participant.objects.count() == 0
    assert DeclineCount.objects.get(study=demo_study).count == 1
    walker.consent(PROLIFIC, decision="decline")
    assert DeclineCount.objects.get(study=demo_study).count == 2


def test_double_click_on_consent_creates_one_participant(demo_study):
    walker = Walker(demo_study)
    signed = walker.signed_entry()
    url = reverse("survey:consent", args=[demo_study.slug])
    first = walker.client.post(url, {"entry": signed, "decision": "agree"})
    second = walker.client.post(url, {"entry": signed, "decision": "agree"})
    assert first.status_code == second.status_code == 302
    assert first["Location"] == second["Location"]
    assert Participant.objects.count() == 1


def test_tampered_consent_form_is_refused(demo_study):
    walker = Walker(demo_study)
    signed = walker.signed_entry()
    response = walker.client.post(
        reverse("survey:consent", args=[demo_study.slug]),
        {"entry": signed[:-2] + "xx", "decision": "agree"},
    )
    assert response.status_code == 400
    assert "expired" in response.content.decode()
    assert Participant.objects.count() == 0


def test_get_of_any_step_redirects_to_the_current_step(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    memorise = walker.url("memorise")
    for name in ["listen", "attention", "demographics", "finish"]:
        response = walker.client.get(walker.url(name))
        assert response.status_code == 302 and response["Location"] == memorise
    response = walker.client.get(walker.url("question", "q1"))
    assert response["Location"] == memorise
    assert walker.client.get(memorise).status_code == 200


def test_reopening_the_link_lands_on_the_current_step(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    response = walker.entry_page()
    assert response.status_code == 302
    assert response["Location"] == walker.url("listen")


def test_back_and_replayed_post_get_400_and_change_nothing(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    started = walker.refresh().step_started_at
    replay = walker.client.post(walker.url("memorise"))
    assert replay.status_code == 400
    text = replay.content.decode()
    assert "already answered" in text and walker.url("listen") in text
    assert walker.refresh().state == State.LISTEN
    assert walker.participant.step_started_at == started


def test_out_of_order_post_is_refused(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    for name in ["listen", "attention", "demographics"]:
        response = walker.client.post(walker.url(name), {"choice": 0, "age": 30})
        assert response.status_code == 400
        assert "not open yet" in response.content.decode()
    response = walker.answer("q1", ["tube-1"])
    assert response.status_code == 400 and "not open yet" in response.content.decode()
    participant = walker.refresh()
    assert participant.state == State.MEMORISE and participant.answers.count() == 0


def test_answer_replay_and_double_click_store_one_answer(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    first = "q1" if walker.refresh().question_order == "q1-first" else "q2"
    assert walker.answer(first, ["tube-1"]).status_code == 302
    again = walker.answer(first, ["tube-2"])
    assert again.status_code == 400
    assert Answer.objects.filter(participant=walker.participant).count() == 1
    assert Answer.objects.get(participant=walker.participant).chosen == ["tube-1"]


def test_second_question_is_not_accepted_before_the_first(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    second = "q2" if walker.refresh().question_order == "q1-first" else "q1"
    response = walker.answer(second, ["tube-1"])
    assert response.status_code == 400
    assert Answer.objects.count() == 0
    get = walker.client.get(walker.url("question", second))
    assert get.status_code == 302


def test_memorise_too_early_is_refused(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    response = walker.client.post(walker.url("memorise"))
    assert response.status_code == 400
    assert "at least 15 seconds" in response.content.decode()
    assert walker.refresh().state == State.MEMORISE


def test_memorise_time_is_a_study_setting(demo_study):
    SurveySettingsFactory(study=demo_study, memorise_seconds=0)
    walker = Walker(demo_study)
    walker.consent()
    assert walker.client.post(walker.url("memorise")).status_code == 302


def test_listen_before_the_audio_could_have_ended_is_refused(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    assert walker.refresh().cell.audio_seconds > 2
    response = walker.client.post(walker.url("listen"))
    assert response.status_code == 400
    assert "has not finished" in response.content.decode()
    assert walker.refresh().state == State.LISTEN
    backdate(walker.participant, walker.participant.cell.audio_seconds)
    assert walker.client.post(walker.url("listen")).status_code == 302


def test_failed_attention_check_finishes_but_is_excluded(demo_study):
    walker = Walker(demo_study)
    walker.complete(passed=False)
    participant = walker.refresh()
    assert participant.attention_passed is False
    assert participant.completion_code


def test_invalid_token_is_404(demo_study):
    url = reverse("survey:memorise", args=[demo_study.slug, "abc:def"])
    assert Walker(demo_study).client.get(url).status_code == 404


def test_prolific_redirects_with_the_valid_or_excluded_code(demo_study):
    SurveySettingsFactory(
        study=demo_study, prolific_code_valid="C0VALID", prolific_code_excluded="C0EXCL"
    )
    walker = Walker(demo_study)
    response = walker.complete(PROLIFIC)
    assert response["Location"] == "https://app.prolific.com/submissions/complete?cc=C0VALID"
    participant = walker.refresh()
    assert (
        participant.worker_id,
        participant.platform_study_id,
        participant.platform_session_id,
    ) == ("5f0a1b2c3d", "st1", "se1")
    other = Walker(demo_study)
    response = other.complete("?PROLIFIC_PID=other1&STUDY_ID=st1&SESSION_ID=se2", passed=False)
    assert response["Location"].endswith("cc=C0EXCL")


def test_mturk_finish_posts_back_to_external_submit(demo_study):
    walker = Walker(demo_study)
    walker.complete(MTURK)
    page = walker.client.get(walker.url("finish")).content.decode()
    assert 'action="https://workersandbox.mturk.com/mturk/externalSubmit"' in page
    assert 'name="assignmentId" value="ASG1"' in page


def test_mturk_preview_assigns_nothing(demo_study):
    walker = Walker(demo_study)
    response = walker.entry_page("?assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&hitId=HIT1")
    assert response.status_code == 200
    assert "Accept the HIT" in response.content.decode()
    assert Participant.objects.count() == 0


@pytest.mark.parametrize(
    ("query", "message"),
    [
        ("?workerId=A1&hitId=H1", "assignmentId"),
        ("?PROLIFIC_PID=", "PROLIFIC_PID"),
        ("?PROLIFIC_PID=bad%20id", "not a valid identifier"),
        ("?test=forged", "test-run link is not valid"),
    ],
)
def test_malformed_entry_links_are_refused(demo_study, query, message):
    response = Walker(demo_study).entry_page(query)
    assert response.status_code == 400
    assert message in response.content.decode()


def test_repeat_worker_is_refused_and_the_original_kept(demo_study):
    prolific_codes(demo_study)
    Walker(demo_study).complete(PROLIFIC)
    original = Participant.objects.get()
    response = Walker(demo_study).entry_page(PROLIFIC)
    assert "already taken part" in response.content.decode()
    assert Participant.objects.get() == original


def test_unfinished_worker_on_another_device_resumes(demo_study):
    prolific_codes(demo_study)
    first = Walker(demo_study)
    first.consent(PROLIFIC)
    response = Walker(demo_study).entry_page(PROLIFIC)
    assert response.status_code == 302
    assert response["Location"] == first.url("memorise")
    assert Participant.objects.count() == 1


def test_repeat_worker_across_the_exclusion_group_is_refused(demo_study):
    from tests.factories import (
        MonologueFactory,
        SceneFactory,
        SceneObjectFactory,
        StudyFactory,
        UtteranceFactory,
    )
    from tests.survey.factories import ExclusionGroupFactory

    group = ExclusionGroupFactory()
    SurveySettingsFactory(study=demo_study, exclusion_group=group)
    other = StudyFactory()
    SceneFactory(study=other)
    SceneObjectFactory(study=other)
    UtteranceFactory(monologue=MonologueFactory(study=other), order=1)
    SurveySettingsFactory(study=other, exclusion_group=group)
    Walker(other).consent(MTURK)
    response = Walker(demo_study).entry_page(MTURK)
    assert "related study" in response.content.decode()
    # Outside the group the same worker is welcome.
    SurveySettingsFactory(study=other).__class__.objects.filter(study=other).update(
        exclusion_group=None
    )
    assert Walker(demo_study).entry_page(MTURK).status_code == 200


def test_test_run_link_is_flagged(demo_study, client, researcher):
    client.force_login(researcher)
    response = client.get(reverse("survey:test-run", args=[demo_study.slug]))
    assert response.status_code == 302
    walker = Walker(demo_study, client)
    query = "?" + response["Location"].split("?", 1)[1]
    walker.consent(query)
    assert walker.refresh().is_test is True


def test_audio_check_comes_before_assignment(demo_study):
    SurveySettingsFactory(study=demo_study, audio_check=True)
    walker = Walker(demo_study)
    response = walker.consent()
    participant = walker.refresh()
    assert participant.state == State.AUDIO_CHECK and participant.cell is None
    assert response["Location"] == walker.url("audio-check")
    page = walker.client.get(walker.url("audio-check")).content.decode()
    # The word is fetched through the participation, under a name that does not say it.
    assert walker.url("audio-check-word", "0.ogg") in page
    assert walker.url("audio-check-word", "1.mp3") in page
    assert f"{participant.audio_check_word}." not in page
    wrong = next(
        w for w in ["apple", "river", "candle", "window"] if w != participant.audio_check_word
    )
    response = walker.client.post(walker.url("audio-check"), {"word": wrong})
    assert response.status_code == 200 and "not the word" in response.content.decode()
    assert walker.refresh().cell is None
    assert walker.participant.audio_check_attempts == 1
    bad = walker.client.post(walker.url("audio-check"), {"word": "banana"})
    assert bad.status_code == 400
    response = walker.client.post(walker.url("audio-check"), {"word": participant.audio_check_word})
    assert response["Location"] == walker.url("memorise")
    assert walker.refresh().cell is not None


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"age": 17}, "between 18 and 100"),
        ({"age": 101}, "between 18 and 100"),
        ({"age": "abc"}, "whole number"),
        ({"gender": "robot"}, "Select a valid choice"),
        ({"native_language": ""}, "Enter your native language"),
    ],
)
def test_demographics_validation(demo_study, data, message):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    walker.answer_both()
    walker.attention()
    response = walker.demographics(**data)
    assert response.status_code == 400
    assert message in response.content.decode()
    assert walker.refresh().state == State.DEMOGRAPHICS


@pytest.mark.parametrize(
    ("question", "objects", "none", "message"),
    [
        ("q1", [], False, "exactly one object"),
        ("q1", ["tube-1", "tube-2"], False, "exactly one object"),
        ("q1", ["spaceship"], False, "Unknown object: spaceship"),
        ("q2", [], False, "at least one object"),
        ("q2", ["tube-1", "tube-1"], False, "chosen twice"),
        ("q1", [], True, "not offered"),
    ],
)
def test_answer_validation(demo_study, question, objects, none, message):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    Participant.objects.filter(pk=walker.participant.pk).update(
        question_order="q1-first" if question == "q1" else "q2-first"
    )
    response = walker.answer(question, objects, none)
    assert response.status_code == 400
    assert message in response.content.decode()
    assert Answer.objects.count() == 0


def test_none_of_these_when_the_study_offers_it(demo_study):
    SurveySettingsFactory(study=demo_study, none_option=True)
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    Participant.objects.filter(pk=walker.participant.pk).update(question_order="q1-first")
    page = walker.client.get(walker.url("question", "q1")).content.decode()
    assert "None of these" in page
    both = walker.answer("q1", ["tube-1"], none=True)
    assert both.status_code == 400 and "not both" in both.content.decode()
    assert walker.answer("q1", [], none=True).status_code == 302
    answer = Answer.objects.get()
    assert answer.none_chosen and answer.chosen == []


def test_question_page_has_accessible_hotspots(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    Participant.objects.filter(pk=walker.participant.pk).update(question_order="q1-first")
    q1 = walker.client.get(walker.url("question", "q1")).content.decode()
    assert q1.count('role="radio"') == 8
    assert 'aria-label="Tube 1" data-object="tube-1"' in q1
    assert "look at it" in q1
    walker.answer("q1", ["tube-1"])
    q2 = walker.client.get(walker.url("question", "q2")).content.decode()
    assert q2.count('role="checkbox"') == 8
    assert "look at that" in q2


def test_events_are_logged_and_validated(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    url = walker.url("events")
    good = {
        "events": [
            {"kind": "play", "t": 10, "utterance": 1},
            {"kind": "ended", "t": 3000, "utterance": 1, "value": 2.8},
        ]
    }
    response = walker.client.post(url, good, content_type="application/json")
    assert response.status_code == 200 and response.json() == {"stored": 2}
    for body, message in [
        ({"events": []}, "non-empty list"),
        (
            {"events": [{"kind": "select", "t": 1, "object": "tube-1", "question": "q1"}]},
            "not expected",
        ),
        ({"events": [{"kind": "play", "t": -1, "utterance": 1}]}, "t must be milliseconds"),
        ({"events": [{"kind": "play", "t": 1, "utterance": 99}]}, "utterance must be between"),
        (
            {"events": [{"kind": "pause", "t": 1, "utterance": 1, "value": "x"}]},
            "value must be seconds",
        ),
        ({"events": [{"kind": "play", "t": 1, "utterance": 1}] * 101}, "At most 100"),
        ([1, 2], "must be"),
    ]:
        response = walker.client.post(url, body, content_type="application/json")
        assert response.status_code == 400, body
        assert message in response.json()["error"]
    bad_json = walker.client.post(url, "{nope", content_type="application/json")
    assert bad_json.status_code == 400
    assert Event.objects.count() == 2


def test_click_events_on_questions(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    walker.listen()
    url = walker.url("events")
    body = {
        "events": [
            {"kind": "select", "t": 5, "object": "tube-1", "question": "q1"},
            {"kind": "unselect", "t": 9, "object": "tube-1", "question": "q1"},
        ]
    }
    assert walker.client.post(url, body, content_type="application/json").status_code == 200
    unknown = {"events": [{"kind": "select", "t": 5, "object": "ufo", "question": "q1"}]}
    response = walker.client.post(url, unknown, content_type="application/json")
    assert response.status_code == 400 and "unknown object" in response.json()["error"]


def test_events_after_completion_are_refused(demo_study):
    walker = Walker(demo_study)
    walker.complete()
    response = walker.client.post(
        walker.url("events"),
        {"events": [{"kind": "hidden", "t": 1}]},
        content_type="application/json",
    )
    assert response.status_code == 400 and "finished" in response.json()["error"]


def test_participant_pages_may_be_framed_for_mturk(demo_study):
    response = Walker(demo_study).entry_page(MTURK)
    assert "X-Frame-Options" not in response


def test_a_study_without_material_is_not_open(db):
    from tests.factories import StudyFactory

    study = StudyFactory()
    response = Walker(study).entry_page()
    assert response.status_code == 503
    assert "not open yet" in response.content.decode()


def test_listen_page_hands_the_prefix_and_replay_policy_to_the_player(demo_study):
    SurveySettingsFactory(study=demo_study, replay_policy="once")
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    page = walker.client.get(walker.url("listen")).content.decode()
    prefix = walker.refresh().cell.prefix
    assert 'data-runs-left="2"' in page  # one play and one replay
    audio = json.loads(
        re.search(r'id="survey-audio" type="application/json">(.*?)</script>', page)[1]
    )
    assert [a["utterance"] for a in audio] == list(range(1, prefix + 1))
    # Each utterance's original, also as the first <source>; the demo's Ogg has no rendition.
    assert all(
        a["url"].endswith(".ogg") and a["sources"] == [{"url": a["url"], "type": "audio/ogg"}]
        for a in audio
    )
    assert 'id="survey-audio"' in page and "onclick" not in page


@pytest.mark.parametrize("lookup", ["annotated", "plain"])
def test_study_problems_name_what_is_missing_however_the_study_was_read(db, lookup):
    from studies.models import Study
    from survey.selectors.settings import study_for_participants, study_problems
    from tests.factories import MonologueFactory, SceneFactory, SceneObjectFactory, StudyFactory

    study = StudyFactory()
    SceneFactory(study=study)
    SceneObjectFactory(study=study)
    MonologueFactory(study=study)  # a monologue without utterances does not count

    def read():
        if lookup == "annotated":
            return study_for_participants(slug=study.slug)
        return Study.objects.get(pk=study.pk)

    assert study_problems(study=read()) == ["the study has no monologue with utterances"]
    study.scene.delete()
    study.scene_objects.all().delete()
    assert study_problems(study=read()) == [
        "the study has no scene",
        "the scene has no objects",
        "the study has no monologue with utterances",
    ]
