"""The Prolific flow: entries refused without completion codes, and one code per participant."""

import importlib

import pytest
from django.apps import apps
from django.urls import reverse

from survey.models import Participant, State, SurveySettings
from survey.selectors.dashboard import dashboard
from tests.survey.factories import SurveySettingsFactory, Walker, prolific_codes

pytestmark = pytest.mark.django_db

PROLIFIC = "?PROLIFIC_PID=5f0a1b2c3d&STUDY_ID=st1&SESSION_ID=se1"
MTURK = "?workerId=A1B2C3&assignmentId=ASG1&hitId=HIT1&turkSubmitTo=https://workersandbox.mturk.com"
NO_CODES = "Prolific participants are refused: this study has no Prolific completion codes."


def body(response) -> str:
    """Return the page's main content, without the header and scripts every page has."""
    text = response.content.decode()
    return text.split('<main id="main"', 1)[1].split("</main>", 1)[0]


@pytest.mark.parametrize("stored", ["none stored", "no valid code"])
def test_a_prolific_entry_without_codes_is_refused_before_consent(demo_study, stored):
    if stored == "no valid code":
        SurveySettingsFactory(study=demo_study, prolific_code_excluded="C0EXCL")
    response = Walker(demo_study).entry_page(PROLIFIC)
    assert response.status_code == 200
    main = body(response)
    assert "This study is not set up yet." in main
    # Nothing else: no consent form, no code, no link.
    assert "<form" not in main and "<a" not in main and "GV" not in main
    assert demo_study.consent_text[:40] not in main
    assert Participant.objects.count() == 0


def test_a_prolific_entry_is_refused_while_the_prolific_entry_is_off(
    demo_study, client, researcher
):
    prolific_codes(demo_study, prolific_completion_url="")
    main = body(Walker(demo_study).entry_page(PROLIFIC))
    assert "This study is not set up yet." in main and "<form" not in main
    assert Walker(demo_study).entry_page(MTURK).status_code == 200
    client.force_login(researcher)
    page = client.get(reverse("survey:dashboard", args=[demo_study.slug])).content.decode()
    assert NO_CODES not in page


def test_a_consent_signed_before_the_codes_were_removed_is_refused(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    signed = walker.signed_entry(PROLIFIC)
    SurveySettings.objects.filter(study=demo_study).update(prolific_code_valid="")
    response = walker.client.post(
        reverse("survey:consent", args=[demo_study.slug]), {"entry": signed, "decision": "agree"}
    )
    assert "This study is not set up yet." in body(response)
    assert Participant.objects.count() == 0


@pytest.mark.parametrize("query", ["", MTURK])
def test_direct_and_mturk_entries_need_no_prolific_codes(demo_study, query):
    assert Walker(demo_study).entry_page(query).status_code == 200
    walker = Walker(demo_study)
    assert walker.consent(query).status_code == 302
    assert walker.refresh().state == State.MEMORISE


def test_a_researchers_test_run_needs_no_prolific_codes(demo_study, client, researcher):
    client.force_login(researcher)
    link = client.get(reverse("survey:test-run", args=[demo_study.slug]))["Location"]
    assert client.get(link).status_code == 200


def test_an_unfinished_prolific_participant_resumes_when_the_codes_are_removed(demo_study):
    prolific_codes(demo_study)
    first = Walker(demo_study)
    first.consent(PROLIFIC)
    SurveySettings.objects.filter(study=demo_study).update(prolific_code_valid="")
    response = Walker(demo_study).entry_page(PROLIFIC)
    assert response["Location"] == first.url("memorise")


def test_the_dashboard_warns_when_prolific_participants_are_refused(demo_study, client, researcher):
    client.force_login(researcher)
    url = reverse("survey:dashboard", args=[demo_study.slug])
    assert NO_CODES in client.get(url).content.decode()
    assert NO_CODES in client.get(url + "?fragment=1").content.decode()
    prolific_codes(demo_study)
    assert dashboard(study=demo_study)["warnings"] == []
    assert "data-warning" not in client.get(url).content.decode()


def test_a_returning_prolific_participant_sees_the_same_code(demo_study):
    settings = prolific_codes(demo_study)
    walker = Walker(demo_study)
    response = walker.complete(PROLIFIC)
    assert response["Location"] == "https://app.prolific.com/submissions/complete?cc=C0VALID"
    participant = walker.refresh()
    assert participant.prolific_code == "C0VALID"
    # The researcher changes the code afterwards: the participant keeps the one they got.
    settings.prolific_code_valid = "C0LATER"
    settings.save()
    for page in [
        walker.client.get(walker.url("finish")),  # a refresh of the finish page
        walker.client.get(walker.entry_page(PROLIFIC)["Location"]),  # a new tab, by the cookie
    ]:
        main = body(page)
        assert "cc=C0VALID" in main and "C0VALID</strong>" in main
        assert "Return to Prolific" in main
        # The app's own code never stands beside the Prolific one.
        assert participant.completion_code not in main and "C0LATER" not in main


def test_an_excluded_prolific_participant_keeps_the_excluded_code(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    response = walker.complete(PROLIFIC, passed=False)
    assert response["Location"].endswith("cc=C0EXCL")
    assert walker.refresh().prolific_code == "C0EXCL"
    assert "C0EXCL</strong>" in body(walker.client.get(walker.url("finish")))


def test_without_an_excluded_code_the_valid_code_is_given(demo_study):
    prolific_codes(demo_study, prolific_code_excluded="")
    walker = Walker(demo_study)
    assert walker.complete(PROLIFIC, passed=False)["Location"].endswith("cc=C0VALID")


def test_codes_removed_during_a_run_end_on_a_page_that_says_so(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    walker.consent(PROLIFIC)
    SurveySettings.objects.filter(study=demo_study).update(prolific_code_valid="")
    walker.memorise()
    walker.listen()
    walker.answer_both()
    walker.attention()
    response = walker.demographics()
    assert response["Location"] == walker.url("finish")
    main = body(walker.client.get(walker.url("finish")))
    assert "no Prolific completion code" in main
    assert walker.refresh().completion_code not in main and "Return to Prolific" not in main


def test_the_migration_stores_the_codes_finished_participants_were_shown(demo_study):
    prolific_codes(demo_study)
    for i, passed in enumerate([True, False]):
        Walker(demo_study).complete(f"?PROLIFIC_PID=old{i}", passed=passed)
    Walker(demo_study).complete()
    Participant.objects.update(prolific_code="")
    migration = importlib.import_module("survey.migrations.0004_technical_problem")
    migration.store_prolific_codes(apps, None)
    codes = dict(Participant.objects.values_list("worker_id", "prolific_code"))
    assert codes == {"old0": "C0VALID", "old1": "C0EXCL", "": ""}
