"""The participant's entry: signed values bound to their study and use, the cookie, the link."""

import pytest
from django.urls import reverse

from studies.bundles import study_import
from studies.management.commands.seed_demo import DEMO_BUNDLE
from survey import signatures
from survey.entry import Entry
from survey.errors import EntryError
from survey.forms import entry_from_query
from survey.models import Participant
from survey.signatures import (
    cookie_sign,
    cookie_unsign,
    entry_sign,
    entry_unsign,
    token_sign,
    token_unsign,
)
from survey.views.participation import cookie_name
from tests.survey.factories import Walker

pytestmark = pytest.mark.django_db

MTURK = "?workerId=A1B2C3&assignmentId=ASG1&hitId=HIT1&turkSubmitTo=https://workersandbox.mturk.com"


@pytest.fixture
def other_study(demo_study):
    """A second open study with the same material under another slug."""
    return study_import(directory=DEMO_BUNDLE, slug="other-study", status="live")


def test_each_signed_value_verifies_only_for_its_study(demo_study, other_study):
    walker = Walker(demo_study)
    walker.consent()
    participant = walker.participant
    assert token_unsign(token_sign(participant), slug=demo_study.slug) == participant.token
    assert token_unsign(token_sign(participant), slug=other_study.slug) is None
    assert cookie_unsign(cookie_sign(participant), slug=demo_study.slug) == participant.token
    assert cookie_unsign(cookie_sign(participant), slug=other_study.slug) is None
    entry = Entry(platform="direct", is_test=True)
    signed = entry_sign(entry, "tok", study=demo_study)
    assert entry_unsign(signed, study=demo_study) == (entry, "tok")
    with pytest.raises(EntryError):
        entry_unsign(signed, study=other_study)
    assert entry_from_query(
        {"test": signatures.test_run_value(demo_study)}, study=demo_study
    ).is_test
    with pytest.raises(EntryError, match="not valid for this study"):
        entry_from_query({"test": signatures.test_run_value(demo_study)}, study=other_study)


def test_each_signed_value_verifies_only_for_its_purpose(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    participant = walker.participant
    slug = demo_study.slug
    assert cookie_unsign(token_sign(participant), slug=slug) is None
    assert token_unsign(cookie_sign(participant), slug=slug) is None
    entry = entry_sign(Entry(platform="direct"), participant.token, study=demo_study)
    assert token_unsign(entry, slug=slug) is None
    with pytest.raises(EntryError):
        entry_from_query({"test": entry}, study=demo_study)
    with pytest.raises(EntryError):
        entry_unsign(signatures.test_run_value(demo_study), study=demo_study)


def test_a_test_run_link_of_one_study_is_refused_by_another(
    demo_study, other_study, client, researcher
):
    client.force_login(researcher)
    link = client.get(reverse("survey:test-run", args=[demo_study.slug]))["Location"]
    query = "?" + link.split("?", 1)[1]
    response = Walker(other_study).entry_page(query)
    assert response.status_code == 400
    assert "not valid for this study" in response.content.decode()
    assert Participant.objects.count() == 0


def test_a_consent_form_of_one_study_creates_nothing_in_another(
    demo_study, other_study, client, researcher
):
    client.force_login(researcher)
    link = client.get(reverse("survey:test-run", args=[demo_study.slug]))["Location"]
    walker = Walker(demo_study, client)
    signed = walker.signed_entry("?" + link.split("?", 1)[1])  # a test-run entry of demo_study
    response = client.post(
        reverse("survey:consent", args=[other_study.slug]), {"entry": signed, "decision": "agree"}
    )
    assert response.status_code == 400
    assert Participant.objects.count() == 0
    # The same form still works for its own study.
    response = client.post(
        reverse("survey:consent", args=[demo_study.slug]), {"entry": signed, "decision": "agree"}
    )
    assert response.status_code == 302
    assert Participant.objects.get().is_test is True


def test_a_step_link_is_no_cookie_and_a_cookie_is_no_step_link(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    participant = walker.participant
    stranger = Walker(demo_study)
    stranger.client.cookies[cookie_name(demo_study)] = token_sign(participant)
    assert stranger.entry_page().status_code == 200  # the consent page, not the participation
    memorise = reverse("survey:memorise", args=[demo_study.slug, cookie_sign(participant)])
    assert stranger.client.get(memorise).status_code == 404
    events = reverse("survey:events", args=[demo_study.slug, cookie_sign(participant)])
    body = {"events": [{"kind": "hidden", "t": 1}]}
    assert stranger.client.post(events, body, content_type="application/json").status_code == 404
    # The real cookie brings the browser back.
    stranger.client.cookies[cookie_name(demo_study)] = cookie_sign(participant)
    response = stranger.entry_page()
    assert response.status_code == 302 and response["Location"] == walker.url("memorise")


@pytest.mark.parametrize(
    ("secure", "samesite", "httponly"),
    [(True, "None", True), (False, "Lax", True), (True, "Strict", False)],
)
def test_participant_cookie_has_the_session_cookie_flags(
    demo_study, settings, secure, samesite, httponly
):
    settings.SESSION_COOKIE_SECURE = secure
    settings.SESSION_COOKIE_SAMESITE = samesite
    settings.SESSION_COOKIE_HTTPONLY = httponly
    name = cookie_name(demo_study)
    walker = Walker(demo_study)
    consent = walker.consent(MTURK)
    # The same worker resuming on another device gets the cookie again.
    resume = Walker(demo_study).entry_page(MTURK)
    assert resume.status_code == 302
    for response in (consent, resume):
        morsel = response.cookies[name]
        assert bool(morsel["secure"]) is secure
        assert morsel["samesite"] == samesite
        assert bool(morsel["httponly"]) is httponly
        header = morsel.output()
        assert (f"SameSite={samesite}" in header) and (("Secure" in header) is secure)


def test_test_run_clears_the_cookie_with_the_same_flags(demo_study, settings, client, researcher):
    settings.SESSION_COOKIE_SAMESITE = "None"
    client.force_login(researcher)
    response = client.get(reverse("survey:test-run", args=[demo_study.slug]))
    morsel = response.cookies[cookie_name(demo_study)]
    assert morsel.value == "" and morsel["max-age"] == 0
    assert morsel["samesite"] == "None" and morsel["secure"] is True


@pytest.mark.parametrize(
    "submit_to",
    [
        "https://workersandbox.mturk.com/x%00y",
        "javascript:alert(1)",
        "https://" + "a" * 300 + ".com",
    ],
)
def test_a_bad_mturk_submit_address_is_refused_before_anything_is_stored(demo_study, submit_to):
    query = f"?workerId=W1&assignmentId=A1&hitId=H1&turkSubmitTo={submit_to}"
    response = Walker(demo_study).entry_page(query)
    assert response.status_code == 400
    assert "turkSubmitTo is not a valid address" in response.content.decode()
    assert Participant.objects.count() == 0


def test_an_invalid_step_link_gets_a_page_with_a_title(client, demo_study):
    """A step link whose token is not valid says so, on a page titled for it (not left blank)."""
    response = client.get(reverse("survey:listen", args=[demo_study.slug, "not-a-token"]))
    html = response.content.decode()
    assert response.status_code == 404 and "This link is not valid." in html
    assert "<title>Something did not fit</title>" in html
