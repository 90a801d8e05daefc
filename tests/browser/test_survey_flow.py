"""A whole participant run in Chromium: consent, memorise, listen, Q1/Q2 on the scene, finish."""

import re

import pytest
from playwright.sync_api import expect

from survey.models import Cell, Event, Participant, State, SurveySettings
from survey.selectors.participants import participant_by_token
from survey.selectors.steps import attention_options
from survey.services.cells import cells_sync
from survey.signatures import token_unsign
from tests.browser.axe import serious_violations
from tests.survey.factories import SurveySettingsFactory

pytestmark = pytest.mark.django_db(transaction=True)


def only_cell(study, monologue: str, prefix: int) -> None:
    """Leave one active cell so the run's audio is known (two utterances, about 6 s)."""
    cells_sync(study=study)
    Cell.objects.filter(study=study).exclude(monologue__slug=monologue, prefix=prefix).update(
        active=False
    )


def check_step(page, step: str) -> None:
    """Assert the page's progress line ("Step k of n: name") and no serious axe-core violation."""
    progress = " ".join(page.locator("[data-progress]").text_content().split())
    assert progress == step
    assert serious_violations(page) == []


def the_scene(page) -> str:
    """Return the selector of the attention check's real scene: the page itself does not say."""
    slug, token = re.search(r"/s/([^/]+)/p/([^/]+)/attention/", page.url).groups()
    participant = participant_by_token(slug=slug, token=token_unsign(token, slug=slug))
    return f"label.scene-choice:has(input[value='{attention_options(participant).index(None)}'])"


def answer_by_mouse(page, objects: list[str]) -> None:
    for slug in objects:
        page.click(f".hotspot[data-object='{slug}']")
    page.click("[data-submit]")


def test_prolific_participant_runs_the_whole_study_and_returns(page, demo_study):
    SurveySettingsFactory(
        study=demo_study,
        memorise_seconds=1,
        prolific_code_valid="CVALID1",
        prolific_code_excluded="CEXCL1",
    )
    only_cell(demo_study, "m1", 2)
    page.route(
        re.compile(r"https://app\.prolific\.com/.*"),
        lambda route: route.fulfill(status=200, content_type="text/html", body="<h1>Prolific</h1>"),
    )
    page.goto(f"/s/{demo_study.slug}/?PROLIFIC_PID=browserpid&STUDY_ID=s1&SESSION_ID=x1")
    check_step(page, "Step 1 of 8: Consent")
    page.get_by_role("button", name="I agree").click()

    page.wait_for_url(re.compile(r"/memorise/$"))
    check_step(page, "Step 2 of 8: Look at the scene")
    assert page.locator(".scene-label").count() == 8
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")

    page.wait_for_url(re.compile(r"/listen/$"))
    check_step(page, "Step 3 of 8: Listen")
    assert page.locator("[data-continue]").is_disabled()
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    assert page.locator("[data-play]").is_disabled()  # replay policy "none"
    check_step(page, "Step 3 of 8: Listen")
    page.click("[data-continue]")

    participant = Participant.objects.get(worker_id="browserpid")
    first, second = ("q1", "q2") if participant.question_order == "q1-first" else ("q2", "q1")
    answers = {"q1": ["tube-1"], "q2": ["tube-1", "connection"]}
    for number, question in enumerate((first, second), start=1):
        page.wait_for_url(re.compile(rf"/question/{question}/$"))
        check_step(page, f"Step {3 + number} of 8: Question {number}")
        role = "radio" if question == "q1" else "checkbox"
        assert page.locator(f".hotspot[role={role}]").count() == 8
        if question == "q2":
            # An un-click is logged too.
            page.click(".hotspot[data-object='box']")
            page.click(".hotspot[data-object='box']")
            page.wait_for_function(
                "() => document.querySelector(\".hotspot[data-object='box']\")"
                ".getAttribute('aria-checked') === 'false'"
            )
        answer_by_mouse(page, answers[question])

    page.wait_for_url(re.compile(r"/attention/$"))
    check_step(page, "Step 6 of 8: Which scene")
    page.click(the_scene(page))
    page.get_by_role("button", name="Continue").click()

    page.wait_for_url(re.compile(r"/about-you/$"))
    check_step(page, "Step 7 of 8: About you")
    page.fill("input[name=age]", "34")
    page.check("input[name=gender][value=non-binary]")
    page.fill("input[name=native_language]", "German")
    page.get_by_role("button", name="Finish").click()

    page.wait_for_url(re.compile(r"https://app\.prolific\.com/submissions/complete\?cc=CVALID1"))
    participant.refresh_from_db()
    assert participant.state == State.COMPLETED and participant.attention_passed is True
    assert {a.question: a.chosen for a in participant.answers.all()} == answers
    kinds = list(Event.objects.filter(participant=participant).values_list("kind", "utterance"))
    assert ("play", 1) in kinds and ("ended", 1) in kinds and ("ended", 2) in kinds
    assert ("unselect", None) in kinds
    played = sum(e.value for e in Event.objects.filter(participant=participant, kind="ended"))
    assert played == pytest.approx(participant.cell.audio_seconds, abs=0.5)

    # The return path: a new tab on the study link shows the finish page with the same code.
    back = page.context.new_page()
    back.goto(f"/s/{demo_study.slug}/?PROLIFIC_PID=browserpid&STUDY_ID=s1&SESSION_ID=x1")
    back.wait_for_url(re.compile(r"/finish/$"))
    check_step(back, "Step 8 of 8: Done")
    assert back.locator("[data-completion-code]").inner_text() == "CVALID1"
    assert back.locator("[data-prolific]").get_attribute("href").endswith("cc=CVALID1")


def test_keyboard_only_run_on_a_phone_shows_the_code(page, demo_study):
    SurveySettingsFactory(study=demo_study, memorise_seconds=1, none_option=True)
    only_cell(demo_study, "m2", 1)
    page.set_viewport_size({"width": 375, "height": 740})
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").focus()
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.focus("[data-countdown]")
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.focus("[data-play]")
    page.keyboard.press("Enter")
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    # Continue takes the focus when the recording ends.
    page.keyboard.press("Enter")
    participant = Participant.objects.get()
    order = ("q1", "q2") if participant.question_order == "q1-first" else ("q2", "q1")
    for question in order:
        page.wait_for_url(re.compile(rf"/question/{question}/$"))
        check_step(
            page, f"Step {4 + order.index(question)} of 8: Question {1 + order.index(question)}"
        )
        box = page.locator(".scene").bounding_box()
        assert box["width"] <= 375
        if question == "q1":
            page.focus(".hotspot[data-object='tube-1']")
            page.keyboard.press("Space")
            page.keyboard.press("ArrowRight")  # moves the choice to the next object
            assert (
                page.locator(".hotspot[aria-checked=true]").get_attribute("data-object") == "tube-2"
            )
        else:
            page.focus("[data-none]")
            page.keyboard.press("Space")
        page.focus("[data-submit]")
        page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/attention/$"))
    page.focus(f"{the_scene(page)} input")
    page.keyboard.press("Space")
    page.get_by_role("button", name="Continue").focus()
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/about-you/$"))
    page.fill("input[name=age]", "25")
    page.check("input[name=gender][value=undisclosed]")
    page.fill("input[name=native_language]", "English")
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/finish/$"))
    participant.refresh_from_db()
    assert page.locator("[data-completion-code]").inner_text() == participant.completion_code
    answers = {a.question: (a.chosen, a.none_chosen) for a in participant.answers.all()}
    assert answers == {"q1": (["tube-2"], False), "q2": ([], True)}
    # Back and refresh land on the finish page, never on an earlier step.
    page.go_back()
    page.reload()
    assert page.url.endswith("/finish/")


def test_sound_check_and_one_replay(page, demo_study):
    SurveySettingsFactory(
        study=demo_study, memorise_seconds=1, audio_check=True, replay_policy="once"
    )
    only_cell(demo_study, "m2", 1)
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/audio-check/$"))
    check_step(page, "Step 2 of 9: Sound check")
    participant = Participant.objects.get()
    assert participant.cell is None  # no condition is used up before the sound check
    page.get_by_role("button", name="Play word").click()
    wrong = next(
        w for w in ["apple", "river", "candle", "window"] if w != participant.audio_check_word
    )
    page.check(f"input[name=word][value={wrong}]")
    page.get_by_role("button", name="Continue").click()
    assert page.get_by_role("alert").inner_text().startswith("That was not the word")
    page.check(f"input[name=word][value={participant.audio_check_word}]")
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-play]:enabled", timeout=30_000)
    assert page.locator("[data-play]").inner_text() == "Play again"
    page.click("[data-play]")
    page.wait_for_selector("[data-player-status]:has-text('Finished.')", timeout=30_000)
    page.wait_for_function("document.querySelector('[data-play]').disabled")
    page.click("[data-continue]")
    page.wait_for_url(re.compile(r"/question/"))
    plays = Event.objects.filter(participant=participant, kind="play").count()
    assert plays == 2


AUDIO = re.compile(r".*\.(ogg|mp3|m4a|wav|webm)(\?.*)?$")


def to_listen(page, study, query: str = "") -> None:
    page.goto(f"/s/{study.slug}/{query}")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))


def test_audio_that_cannot_play_offers_a_retry_then_a_way_out(page, demo_study):
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    only_cell(demo_study, "m1", 2)
    page.route(AUDIO, lambda route: route.abort())
    to_listen(page, demo_study)
    problem = page.locator("[data-problem]")
    status = page.locator("[data-player-status]")
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-problem]:visible")
    check_step(page, "Step 3 of 8: Listen")  # the problem report too
    assert "could not be played" in problem.inner_text()
    assert page.get_by_role("button", name="Try again").is_visible()
    assert not page.locator("[data-problem-exit]").is_visible()  # no way out after one failure
    # The message stays: no idle prompt replaces it, and Continue stays shut.
    page.wait_for_timeout(500)
    assert "could not be played" in problem.inner_text()
    assert "Press Play" not in status.inner_text()
    assert page.locator("[data-continue]").is_disabled()

    page.get_by_role("button", name="Try again").click()
    page.wait_for_selector("[data-problem-exit]:visible")
    assert "could still not be played" in problem.inner_text()
    page.get_by_role("button", name="The recording does not play: end the study").click()

    page.wait_for_url(re.compile(r"/ended/$"))
    check_step(page, "Step 3 of 8: Listen")
    participant = Participant.objects.get()
    assert participant.state == State.TECHNICAL_PROBLEM and participant.reserved_until is None
    assert page.locator("[data-completion-code]").inner_text() == participant.completion_code
    kinds = list(Event.objects.filter(participant=participant).values_list("kind", "utterance"))
    # Each attempt logs its play and its failure; the exit comes last.
    assert kinds == [("play", 1), ("error", 1), ("play", 1), ("error", 1), ("technical", 1)]
    # Back and refresh stay on the end page.
    page.go_back()
    page.reload()
    assert page.url.endswith("/ended/")


def test_prolific_participant_whose_audio_stalls_returns_with_the_technical_code(
    page, demo_study, monkeypatch
):
    monkeypatch.setattr("survey.views.steps.AUDIO_STALL_SECONDS", 1)
    SurveySettingsFactory(
        study=demo_study,
        memorise_seconds=1,
        prolific_code_valid="CVALID1",
        prolific_code_technical="CTECH1",
    )
    only_cell(demo_study, "m1", 2)
    stalled = []
    # The audio requests are never answered: the player must give up on its own.
    page.route(AUDIO, stalled.append)
    page.route(
        re.compile(r"https://app\.prolific\.com/.*"),
        lambda route: route.fulfill(status=200, content_type="text/html", body="<h1>Prolific</h1>"),
    )
    to_listen(page, demo_study, "?PROLIFIC_PID=stalledpid&STUDY_ID=s1&SESSION_ID=x1")
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-problem]:visible", timeout=5_000)
    page.get_by_role("button", name="Try again").click()
    page.wait_for_selector("[data-problem-exit]:visible", timeout=5_000)
    assert stalled
    page.get_by_role("button", name="The recording does not play: end the study").click()
    page.wait_for_url("https://app.prolific.com/submissions/complete?cc=CTECH1")
    participant = Participant.objects.get(worker_id="stalledpid")
    assert participant.state == State.TECHNICAL_PROBLEM and participant.prolific_code == "CTECH1"
    assert Event.objects.filter(participant=participant, kind="error").count() == 2

    # The return path: the study link again, in a new tab, finds the same end and code.
    back = page.context.new_page()
    back.goto(f"/s/{demo_study.slug}/?PROLIFIC_PID=stalledpid&STUDY_ID=s1&SESSION_ID=x1")
    back.wait_for_url(re.compile(r"/ended/$"))
    assert back.locator("[data-completion-code]").inner_text() == "CTECH1"
    assert back.locator("[data-prolific]").get_attribute("href").endswith("cc=CTECH1")


def test_a_researcher_sets_the_missing_prolific_codes_and_launches(page, login):
    from tests.factories import ResearcherFactory
    from tests.studies.builder_material import clean_study

    ResearcherFactory(username="prolific-researcher")
    study = clean_study(slug="no-codes")
    SurveySettings.objects.filter(study=study).update(
        prolific_code_valid="", prolific_code_excluded="", prolific_code_technical=""
    )
    login("prolific-researcher")
    page.goto(f"/studies/{study.slug}/")
    line = page.locator(".readiness .finding.error")
    expect(line).to_have_count(1)
    expect(line).to_contain_text(
        "Prolific participants would be refused: the Prolific entry is on without its completion "
        "codes (missing: completed, failed the attention check, technical problem)."
    )
    expect(page.get_by_role("button", name="Launch")).to_be_disabled()
    assert serious_violations(page) == []

    line.get_by_role("link").click()
    page.wait_for_url(re.compile(rf"/survey/{study.slug}/settings/$"))
    page.get_by_label("Prolific code: completed").fill("C1OK")
    page.get_by_label("Prolific code: failed the attention check").fill("C1EXCL")
    page.get_by_label("Prolific code: technical problem").fill("C1TECH")
    page.get_by_role("button", name="Save the settings").click()
    expect(page.locator(".messages")).to_contain_text("Survey settings saved")

    page.goto(f"/studies/{study.slug}/")
    expect(page.locator(".readiness-clean")).to_contain_text("Nothing to fix.")
    page.get_by_role("button", name="Launch").click()
    expect(page.locator(".study-status")).to_have_attribute("data-status", "live")
    assert SurveySettings.objects.get(study=study).prolific_code_technical == "C1TECH"


def test_a_sound_check_word_that_cannot_play_offers_a_retry_then_the_technical_code(
    page, demo_study
):
    SurveySettingsFactory(
        study=demo_study,
        audio_check=True,
        prolific_code_valid="CVALID1",
        prolific_code_excluded="CEXCL1",
        prolific_code_technical="CTECH1",
    )
    page.route(AUDIO, lambda route: route.abort())
    page.route(re.compile(r".*/audio-check/word/.*"), lambda route: route.abort())
    page.route(
        re.compile(r"https://app\.prolific\.com/.*"),
        lambda route: route.fulfill(status=200, content_type="text/html", body="<h1>Prolific</h1>"),
    )
    entry = f"/s/{demo_study.slug}/?PROLIFIC_PID=wordpid&STUDY_ID=s1&SESSION_ID=x1"
    errors = []
    page.on("pageerror", errors.append)
    page.goto(entry)
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/audio-check/$"))
    problem = page.locator("[data-problem]")
    page.get_by_role("button", name="Play word").click()
    expect(problem).to_be_visible()
    expect(problem).to_contain_text("The recording could not be played.")
    expect(page.get_by_role("button", name="Try again")).to_be_focused()
    expect(page.locator("[data-problem-exit]")).to_be_hidden()
    check_step(page, "Step 2 of 9: Sound check")

    page.get_by_role("button", name="Try again").click()
    expect(problem).to_contain_text("could still not be played")
    exit_button = page.get_by_role("button", name="The recording does not play: end the study")
    expect(exit_button).to_be_visible()
    check_step(page, "Step 2 of 9: Sound check")
    exit_button.click()
    page.wait_for_url("https://app.prolific.com/submissions/complete?cc=CTECH1")
    assert errors == []  # no uncaught "The element has no supported sources"
    participant = Participant.objects.get(worker_id="wordpid")
    assert participant.state == State.TECHNICAL_PROBLEM and participant.cell is None
    assert participant.prolific_code == "CTECH1"

    # The study link again finds the same end and the way back to Prolific.
    back = page.context.new_page()
    back.goto(entry)
    back.wait_for_url(re.compile(r"/ended/$"))
    assert back.locator("[data-completion-code]").inner_text() == "CTECH1"
    assert back.locator("[data-prolific]").get_attribute("href").endswith("cc=CTECH1")


def test_a_participant_passes_both_checks_through_pages_that_name_no_answer(page, demo_study):
    SurveySettingsFactory(study=demo_study, memorise_seconds=1, audio_check=True)
    only_cell(demo_study, "m2", 1)
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/audio-check/$"))
    participant = Participant.objects.get()
    word = participant.audio_check_word
    html = page.content()
    assert f"{word}.ogg" not in html and f"{word}.mp3" not in html
    with page.expect_response(lambda r: "/audio-check/word/" in r.url) as heard:
        page.get_by_role("button", name="Play word").click()
    assert heard.value.status in (200, 206)
    page.wait_for_timeout(300)
    expect(page.locator("[data-problem]")).to_be_hidden()
    page.check(f"input[name=word][value={word}]")
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    page.click("[data-continue]")
    for _ in range(2):
        page.wait_for_url(re.compile(r"/question/q[12]/$"))
        answer_by_mouse(page, ["tube-1"])
    page.wait_for_url(re.compile(r"/attention/$"))
    check_step(page, "Step 7 of 9: Which scene")
    pictures = page.locator("label.scene-choice img")
    expect(pictures).to_have_count(1 + demo_study.distractors.count())
    html = page.content()
    stored = [demo_study.scene.image.name, *(d.image.name for d in demo_study.distractors.all())]
    assert [name for name in stored if name.rsplit("/", 1)[-1] in html] == []
    # Every picture is shown, fetched through the participation.
    page.wait_for_function(
        "() => [...document.querySelectorAll('label.scene-choice img')]"
        ".every((img) => img.complete && img.naturalWidth > 0)"
    )
    page.click(the_scene(page))
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/about-you/$"))
    participant.refresh_from_db()
    assert participant.attention_passed is True and participant.audio_check_attempts == 0
