"""What the participant pages render from the server: step k of n, the choice so far, the replay."""

import json
import re
from pathlib import PurePosixPath

import pytest

from survey.audio import AUDIO_CHECK_FOLDER
from survey.models import Cell, Event, State, SurveySettings
from survey.selectors.steps import (
    attention_options,
    current_choice,
    listening,
    participant_progress,
)
from survey.services.cells import cells_sync
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db


def one_cell(study, prefix: int = 2, **settings) -> None:
    """Leave the single active cell m1 prefix (two utterances by default), order Q1 first."""
    SurveySettingsFactory(study=study, memorise_seconds=1, **settings)
    cells_sync(study=study)
    Cell.objects.filter(study=study).exclude(monologue__slug="m1", prefix=prefix).update(
        active=False
    )


def walker_at(study, step: str, **settings) -> Walker:
    one_cell(study, **settings)
    walker = Walker(study)
    assert walker.consent().status_code == 302
    walker.participant.question_order = "q1-first"
    walker.participant.save(update_fields=["question_order"])
    if step in ("listen", "question"):
        assert walker.memorise().status_code == 302
    if step == "question":
        assert walker.listen().status_code == 302
    return walker


def post_events(walker: Walker, *events: dict):
    return walker.client.post(
        walker.url("events"), json.dumps({"events": list(events)}), content_type="application/json"
    )


def step_line(html: str) -> str:
    match = re.search(
        r"data-progress><span[^>]*>(Step \d+ of \d+)</span><span[^>]*>: ([^<]+)<", html
    )
    assert match, "no progress line on the page"
    return f"{match.group(1)}: {match.group(2)}"


# ---- step k of n


@pytest.mark.parametrize(
    ("state", "audio_check", "question", "expected"),
    [
        (State.CONSENT, False, 1, (1, 8, "Consent")),
        (State.MEMORISE, False, 1, (2, 8, "Look at the scene")),
        (State.LISTEN, False, 1, (3, 8, "Listen")),
        (State.QUESTIONS, False, 1, (4, 8, "Question 1")),
        (State.QUESTIONS, False, 2, (5, 8, "Question 2")),
        (State.ATTENTION, False, 1, (6, 8, "Which scene")),
        (State.DEMOGRAPHICS, False, 1, (7, 8, "About you")),
        (State.COMPLETED, False, 1, (8, 8, "Done")),
        (State.TECHNICAL_PROBLEM, False, 1, (3, 8, "Listen")),
        (State.AUDIO_CHECK, True, 1, (2, 9, "Sound check")),
        (State.LISTEN, True, 1, (4, 9, "Listen")),
        (State.COMPLETED, True, 1, (9, 9, "Done")),
    ],
)
def test_every_step_has_its_number(state, audio_check, question, expected):
    progress = participant_progress(state=state, audio_check=audio_check, question=question)
    assert (progress.step, progress.total, progress.name) == expected


@pytest.mark.parametrize(
    ("state", "audio_check", "question", "message"),
    [
        (State.QUESTIONS, False, 3, "question must be 1 or 2"),
        (State.QUESTIONS, False, 0, "question must be 1 or 2"),
        (State.AUDIO_CHECK, False, 1, "is not a step"),
        ("nowhere", False, 1, "is not a step"),
    ],
)
def test_a_step_that_does_not_exist_has_no_number(state, audio_check, question, message):
    with pytest.raises(ValueError, match=message):
        participant_progress(state=state, audio_check=audio_check, question=question)


def test_every_participant_page_shows_step_k_of_n(demo_study):
    one_cell(demo_study, audio_check=True)
    walker = Walker(demo_study)
    assert step_line(walker.entry_page().content.decode()) == "Step 1 of 9: Consent"
    assert walker.consent().status_code == 302
    seen = [step_line(walker.client.get(walker.url("audio-check")).content.decode())]
    walker.client.post(walker.url("audio-check"), {"word": walker.refresh().audio_check_word})
    walker.participant.question_order = "q1-first"
    walker.participant.save(update_fields=["question_order"])
    seen.append(step_line(walker.client.get(walker.url("memorise")).content.decode()))
    walker.memorise()
    seen.append(step_line(walker.client.get(walker.url("listen")).content.decode()))
    walker.listen()
    seen.append(step_line(walker.client.get(walker.url("question", "q1")).content.decode()))
    walker.answer("q1", ["tube-1"])
    seen.append(step_line(walker.client.get(walker.url("question", "q2")).content.decode()))
    walker.answer("q2", ["tube-1"])
    seen.append(step_line(walker.client.get(walker.url("attention")).content.decode()))
    walker.attention()
    seen.append(step_line(walker.client.get(walker.url("demographics")).content.decode()))
    bad = walker.demographics(age=7)
    assert bad.status_code == 400 and step_line(bad.content.decode()) == "Step 8 of 9: About you"
    walker.demographics()
    seen.append(step_line(walker.client.get(walker.url("finish")).content.decode()))
    assert seen == [
        "Step 2 of 9: Sound check",
        "Step 3 of 9: Look at the scene",
        "Step 4 of 9: Listen",
        "Step 5 of 9: Question 1",
        "Step 6 of 9: Question 2",
        "Step 7 of 9: Which scene",
        "Step 8 of 9: About you",
        "Step 9 of 9: Done",
    ]


def test_a_participant_keeps_the_steps_they_started_with(demo_study):
    walker = walker_at(demo_study, "listen")
    # The researcher turns the sound check on mid-study: this participant never had it.
    SurveySettings.objects.filter(study=demo_study).update(audio_check=True)
    html = walker.client.get(walker.url("listen")).content.decode()
    assert step_line(html) == "Step 3 of 8: Listen"


def test_the_question_order_numbers_the_steps(demo_study):
    walker = walker_at(demo_study, "question")
    walker.participant.question_order = "q2-first"
    walker.participant.save(update_fields=["question_order"])
    html = walker.client.get(walker.url("question", "q2")).content.decode()
    assert step_line(html) == "Step 4 of 8: Question 1" and "Question 1 of 2" in html


# ---- the choice so far


def question_page(walker: Walker, which: str = "q1") -> str:
    response = walker.client.get(walker.url("question", which))
    assert response.status_code == 200
    return response.content.decode()


def checked(html: str) -> list[str]:
    return re.findall(r'aria-checked="true"\s+aria-label="[^"]*" data-object="([^"]+)"', html)


def test_the_question_asks_what_the_speaker_had_said(demo_study):
    html = re.sub(r"\s+", " ", question_page(walker_at(demo_study, "question")))
    assert "if the speaker had said <strong>“look at it”</strong>" in html
    assert "would have said" not in html


def test_a_reloaded_question_shows_the_choice_so_far(demo_study):
    walker = walker_at(demo_study, "question")
    assert checked(question_page(walker)) == [] and "Nothing chosen yet." in question_page(walker)
    clicks = [
        {"kind": "select", "t": 1, "question": "q1", "object": "box"},
        {"kind": "unselect", "t": 2, "question": "q1", "object": "box"},
        {"kind": "select", "t": 2, "question": "q1", "object": "tube-2"},
    ]
    assert post_events(walker, *clicks).status_code == 200
    html = question_page(walker)
    assert checked(html) == ["tube-2"]
    assert "Chosen: Tube 2." in html
    assert '<input type="hidden" name="object" value="tube-2">' in html
    assert re.search(r"data-submit\s*>Continue", html)  # Continue is enabled
    # Q1 takes one object: a select without its unselect still replaces the last one.
    post_events(walker, {"kind": "select", "t": 3, "question": "q1", "object": "holder-1"})
    assert current_choice(participant=walker.refresh(), question="q1") == (["holder-1"], False)
    # The submitted answer moves on; Q2 starts empty, whatever Q1 had.
    assert walker.answer("q1", ["holder-1"]).status_code == 302
    assert checked(question_page(walker, "q2")) == []


def test_q2_keeps_every_object_and_none_of_these(demo_study):
    walker = walker_at(demo_study, "question", none_option=True)
    walker.answer("q1", ["tube-1"])
    post_events(
        walker,
        {"kind": "select", "t": 1, "question": "q2", "object": "tube-1"},
        {"kind": "select", "t": 2, "question": "q2", "object": "box"},
        {"kind": "select", "t": 3, "question": "q2", "object": "learner"},
        {"kind": "unselect", "t": 4, "question": "q2", "object": "box"},
    )
    html = question_page(walker, "q2")
    assert checked(html) == ["tube-1", "learner"] and "Chosen: Tube 1, Learner." in html
    post_events(
        walker,
        {"kind": "unselect", "t": 5, "question": "q2", "object": "tube-1"},
        {"kind": "unselect", "t": 5, "question": "q2", "object": "learner"},
        {"kind": "none", "t": 6, "question": "q2"},
    )
    html = question_page(walker, "q2")
    assert checked(html) == [] and "Chosen: none of these." in html
    assert re.search(r"data-none checked", html)
    post_events(
        walker,
        {"kind": "none-off", "t": 7, "question": "q2"},
        {"kind": "select", "t": 7, "question": "q2", "object": "teacher"},
    )
    html = question_page(walker, "q2")
    assert checked(html) == ["teacher"] and "data-none checked" not in html


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ({"kind": "none", "t": 1}, "a none event needs question"),
        ({"kind": "none", "t": 1, "question": "q3"}, "question 'q3' is not q1 or q2"),
        ({"kind": "none-off", "t": 1, "question": "q1", "object": "box"}, "has no field 'object'"),
        ({"kind": "select", "t": 1, "question": "q1", "object": "ufo"}, "unknown object 'ufo'"),
    ],
)
def test_a_bad_click_changes_no_choice(demo_study, event, message):
    walker = walker_at(demo_study, "question", none_option=True)
    post_events(walker, {"kind": "select", "t": 1, "question": "q1", "object": "box"})
    response = post_events(walker, event)
    assert response.status_code == 400 and message in response.json()["error"]
    assert checked(question_page(walker)) == ["box"]


def test_none_of_these_is_not_rendered_where_the_study_does_not_offer_it(demo_study):
    walker = walker_at(demo_study, "question")
    post_events(walker, {"kind": "none", "t": 1, "question": "q1"})
    html = question_page(walker)
    assert "Chosen: none of these." not in html and "data-none" not in html


def test_a_none_event_belongs_to_the_questions(demo_study):
    walker = walker_at(demo_study, "listen")
    response = post_events(walker, {"kind": "none", "t": 1, "question": "q1"})
    assert response.status_code == 400 and "not expected at step listen" in response.json()["error"]
    assert Event.objects.count() == 0


# ---- the replay policy


def run(last: int = 2, start: int = 1) -> list[dict]:
    """Return the events of playing utterances start..last to their ends."""
    events = []
    for utterance in range(start, last + 1):
        events.append({"kind": "play", "t": 10 * utterance, "utterance": utterance})
        events.append(
            {"kind": "ended", "t": 10 * utterance + 5, "utterance": utterance, "value": 3}
        )
    return events


def listen_page(walker: Walker) -> str:
    response = walker.client.get(walker.url("listen"))
    assert response.status_code == 200
    return response.content.decode()


def tracks(html: str) -> list[int]:
    data = re.search(r'<script id="survey-audio" type="application/json">(.*?)</script>', html)
    return [track["utterance"] for track in json.loads(data.group(1))]


def test_no_replay_holds_after_a_reload(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    html = listen_page(walker)
    assert "data-play>Play<" in html and tracks(html) == [1, 2]
    assert re.search(r"data-continue disabled", html)
    assert post_events(walker, *run()).status_code == 200
    html = listen_page(walker)
    assert "You have heard this recording." in html
    assert "data-play" not in html.replace("data-player", "") and tracks(html) == []
    assert not re.search(r"data-continue disabled", html)
    before = Event.objects.count()
    response = post_events(walker, {"kind": "play", "t": 1, "utterance": 1})
    assert response.status_code == 400
    assert "heard to its end once" in response.json()["error"]
    assert "allows no further play" in response.json()["error"]
    assert Event.objects.count() == before
    # Continue still works: the recording was heard.
    walker.refresh()
    assert walker.listen().status_code == 302 and walker.refresh().state == State.QUESTIONS


def test_a_replay_in_the_same_batch_as_the_end_is_refused_whole(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    response = post_events(walker, *run(), {"kind": "play", "t": 99, "utterance": 1})
    assert response.status_code == 400 and "event 5:" in response.json()["error"]
    assert Event.objects.count() == 0


def test_one_replay_is_offered_once(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="once")
    post_events(walker, *run())
    html = listen_page(walker)
    assert "data-play>Play again<" in html and tracks(html) == [1, 2]
    assert 'data-runs-left="1"' in html and "You may play it again." in html
    assert post_events(walker, *run()).status_code == 200
    html = listen_page(walker)
    assert tracks(html) == [] and "You have heard this recording." in html
    response = post_events(walker, {"kind": "play", "t": 1, "utterance": 2})
    assert response.status_code == 400 and "heard to its end 2 times" in response.json()["error"]


def test_unlimited_replays_are_never_refused(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="unlimited")
    for _ in range(3):
        assert post_events(walker, *run()).status_code == 200
    html = listen_page(walker)
    assert 'data-runs-left=""' in html and "data-play>Play again<" in html


def test_a_reload_mid_way_resumes_after_the_last_part_heard(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    post_events(walker, *run(last=1), {"kind": "play", "t": 30, "utterance": 2})
    heard = listening(participant=walker.refresh())
    assert (heard.heard, heard.runs_left, heard.resume_at) == (0, 1, 2)
    html = listen_page(walker)
    assert "data-play>Play the rest<" in html and 'data-resume-at="2"' in html
    assert "Stopped before part 2 of 2." in html
    assert re.search(r"data-continue disabled", html)  # not heard to the end yet
    assert post_events(walker, *run(start=2)).status_code == 200
    assert "You have heard this recording." in listen_page(walker)


def test_the_replay_count_uses_only_the_last_part(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    # The first part ended twice (a page of an earlier version started over): no full run yet.
    post_events(walker, *run(last=1), *run(last=1))
    assert listening(participant=walker.refresh()).may_play


def test_a_refused_step_still_says_where_the_participant_is(demo_study):
    walker = walker_at(demo_study, "question")
    walker.answer("q1", ["tube-1"])
    response = walker.answer("q1", ["tube-2"])  # Back, then the first question again
    assert response.status_code == 400
    assert step_line(response.content.decode()) == "Step 5 of 8: Question 2"


def audio_urls(html: str) -> list[str]:
    data = re.search(r'<script id="survey-audio" type="application/json">(.*?)</script>', html)
    return [source["url"] for track in json.loads(data.group(1)) for source in track["sources"]]


def test_the_recording_is_served_only_while_the_policy_allows_a_play(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    urls = audio_urls(listen_page(walker))
    assert len(urls) == 2 and all("/listen/audio/" in url for url in urls)
    assert [url.rsplit("/", 2)[1:] for url in urls] == [["1", "0.ogg"], ["2", "0.ogg"]]
    first = walker.client.get(urls[0])
    assert first.status_code == 200 and first["Content-Type"] == "audio/ogg"
    assert first["Cache-Control"] == "no-store"
    assert b"".join(first.streaming_content).startswith(b"OggS")
    post_events(walker, *run())
    refused = walker.client.get(urls[1])
    assert refused.status_code == 403
    assert refused.content == b"The recording was heard as often as the study allows."


def test_one_replay_serves_the_recording_twice_then_no_more(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="once")
    url = audio_urls(listen_page(walker))[0]
    post_events(walker, *run())
    assert walker.client.get(url).status_code == 200
    post_events(walker, *run())
    assert walker.client.get(url).status_code == 403


def test_the_recording_is_not_served_after_the_listening_step(demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="unlimited")
    url = audio_urls(listen_page(walker))[0]
    walker.listen()
    response = walker.client.get(url)
    assert response.status_code == 403 and response.content == b"The listening step is over."


@pytest.mark.parametrize(
    "tail", ["3/0.ogg", "1/1.ogg", "1/0.mp3", "1/x.ogg", "1/0", "1/-1.ogg", "1/00000000000009.ogg"]
)
def test_a_recording_outside_the_prefix_is_not_served(demo_study, tail):
    walker = walker_at(demo_study, "listen")
    url = audio_urls(listen_page(walker))[0].rsplit("/", 2)[0] + "/" + tail
    response = walker.client.get(url)
    assert response.status_code == 404 and response.content == b"No such recording."


def test_a_recording_needs_a_valid_participation(demo_study):
    walker = walker_at(demo_study, "listen")
    url = audio_urls(listen_page(walker))[0]
    token = url.split("/p/")[1].split("/")[0]
    response = walker.client.get(url.replace(token, token[:-2] + "xx"))
    assert response.status_code == 404


WORDS = ("apple", "river", "candle", "window")


def file_names(study) -> list[str]:
    """Return the file names of the scene and the distractors, as stored."""
    names = [study.scene.image.name, *(d.image.name for d in study.distractors.all())]
    return [PurePosixPath(name).name for name in names]


def test_no_participant_page_names_a_checks_answer(demo_study):
    one_cell(demo_study, audio_check=True)
    walker = Walker(demo_study)
    walker.consent()
    pages = {"audio-check": walker.client.get(walker.url("audio-check")).content.decode()}
    word = walker.refresh().audio_check_word
    walker.client.post(walker.url("audio-check"), {"word": word})
    pages["memorise"] = walker.client.get(walker.url("memorise")).content.decode()
    walker.memorise()
    pages["listen"] = walker.client.get(walker.url("listen")).content.decode()
    walker.listen()
    pages["question"] = walker.client.get(walker.url("question", "q1"), follow=True)
    pages["question"] = pages["question"].content.decode()
    walker.answer_both()
    pages["attention"] = walker.client.get(walker.url("attention")).content.decode()
    secrets = [*file_names(demo_study), *(f"{w}.ogg" for w in WORDS), *(f"{w}.mp3" for w in WORDS)]
    for step, html in pages.items():
        assert [s for s in secrets if s in html] == [], step
        assert "/media/" not in html and "audio-check/" + word not in html, step
    pictures = re.findall(r'<img src="([^"]+)" alt="Scene \d">', pages["attention"])
    assert pictures == [walker.url("attention-picture", i) for i in range(len(pictures))]
    assert len(pictures) == 1 + demo_study.distractors.count()


def test_the_attention_pictures_are_served_only_during_the_check(demo_study):
    walker = walker_at(demo_study, "question")
    walker.answer_both()
    options = attention_options(walker.refresh())
    scene = options.index(None)
    response = walker.client.get(walker.url("attention-picture", scene))
    assert response.status_code == 200 and response["Cache-Control"] == "no-store"
    assert "Content-Disposition" not in response
    assert b"".join(response.streaming_content) == demo_study.scene.image.open("rb").read()
    beyond = walker.client.get(walker.url("attention-picture", len(options)))
    assert beyond.status_code == 404 and beyond.content == b"No such picture."
    walker.attention()
    over = walker.client.get(walker.url("attention-picture", scene))
    assert over.status_code == 403 and over.content == b"The attention check is over."


def test_the_scene_is_served_only_at_the_steps_that_draw_it(demo_study):
    walker = walker_at(demo_study, "listen")
    url = walker.url("scene-picture")
    response = walker.client.get(url)
    assert response.status_code == 200 and "Content-Disposition" not in response
    walker.listen()
    walker.answer_both()
    assert walker.client.get(url).status_code == 403


def test_the_sound_check_word_is_served_only_during_the_check(demo_study):
    one_cell(demo_study, audio_check=True)
    walker = Walker(demo_study)
    walker.consent()
    word = walker.refresh().audio_check_word
    ogg = walker.client.get(walker.url("audio-check-word", "0.ogg"))
    assert ogg.status_code == 200 and ogg["Content-Type"] == "audio/ogg"
    assert ogg["Cache-Control"] == "no-store" and "Content-Disposition" not in ogg
    expected = (AUDIO_CHECK_FOLDER / f"{word}.ogg").read_bytes()
    assert b"".join(ogg.streaming_content) == expected
    mp3 = walker.client.get(walker.url("audio-check-word", "1.mp3"))
    assert mp3.status_code == 200 and mp3["Content-Type"] == "audio/mpeg"
    for name in ("1.ogg", "2.mp3", f"{word}.ogg", "x"):
        assert walker.client.get(walker.url("audio-check-word", name)).status_code == 404
    walker.client.post(walker.url("audio-check"), {"word": word})
    over = walker.client.get(walker.url("audio-check-word", "0.ogg"))
    assert over.status_code == 403 and over.content == b"The sound check is over."


def test_every_sound_check_word_ships_as_ogg_and_mp3():
    for word in WORDS:
        assert (AUDIO_CHECK_FOLDER / f"{word}.ogg").read_bytes().startswith(b"OggS")
        mp3 = (AUDIO_CHECK_FOLDER / f"{word}.mp3").read_bytes()
        assert mp3.startswith(b"ID3") or mp3[0] == 0xFF
