"""The Content-Security-Policy: self only and no inline script; only MTurk may frame participants."""

import re
from pathlib import Path

import pytest
from django.test import Client

from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db

ROOT = Path(__file__).resolve().parent.parent
MTURK_WORKER_SITES = "https://worker.mturk.com https://workersandbox.mturk.com"
SITE_POLICY = {
    "default-src": "'self'",
    "script-src": "'self'",
    "style-src": "'self'",
    "img-src": "'self'",
    "object-src": "'none'",
    "base-uri": "'none'",
    "form-action": "'self'",
    "frame-ancestors": "'none'",
}
# Without form-action: the last form goes on to Prolific (by a redirect) or posts to MTurk.
PARTICIPANT_POLICY = {
    **{name: value for name, value in SITE_POLICY.items() if name != "form-action"},
    "frame-ancestors": MTURK_WORKER_SITES,
}


def policy(response) -> dict[str, str]:
    directives = (
        part.strip().split(" ", 1) for part in response["Content-Security-Policy"].split(";")
    )
    return dict(directives)


def test_staff_pages_run_only_this_servers_script_and_may_not_be_framed(demo_study, researcher):
    client = Client()
    response = client.get("/accounts/login/")
    assert response.status_code == 200
    assert policy(response) == SITE_POLICY
    assert response["X-Frame-Options"] == "DENY"
    client.force_login(researcher)
    # Swagger UI's style sheet draws its icons as data: images; no other page may load one.
    docs = {**SITE_POLICY, "img-src": "'self' data:"}
    pages = {"/api/docs/": docs, "/api/docs/?script=": docs, "/api/schema/": SITE_POLICY}
    for url, expected in pages.items():
        response = client.get(url)
        assert response.status_code == 200, url
        assert policy(response) == expected, url
        assert response["X-Frame-Options"] == "DENY", url
    for url in ["/", f"/survey/{demo_study.slug}/", f"/modeling/{demo_study.slug}/", "/admin/"]:
        response = client.get(url)
        assert response.status_code == 200, url
        assert policy(response) == SITE_POLICY, url
        assert response["X-Frame-Options"] == "DENY", url


def test_participant_pages_may_be_framed_by_the_mturk_worker_sites_only(demo_study):
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    walker = Walker(demo_study)
    responses = {"entry": walker.entry_page("?workerId=W1&assignmentId=A1&hitId=H1")}
    responses["consent"] = walker.consent("?workerId=W1&assignmentId=A1&hitId=H1")
    responses["memorise"] = walker.client.get(walker.url("memorise"))
    responses["events"] = walker.client.post(
        walker.url("events"), "[]", content_type="application/json"
    )
    responses["bad link"] = walker.client.get(f"/s/{demo_study.slug}/p/forged/memorise/")
    walker.memorise()
    walker.listen()
    walker.answer_both()
    walker.attention()
    walker.demographics()
    responses["finish"] = walker.client.get(walker.url("finish"))
    assert responses["finish"].status_code == 200
    assert 'action="https://workersandbox.mturk.com/mturk/externalSubmit"' in (
        responses["finish"].content.decode()
    )
    for name, response in responses.items():
        assert policy(response) == PARTICIPANT_POLICY, name
        # X-Frame-Options cannot name a site: frame-ancestors alone decides, so they agree.
        assert "X-Frame-Options" not in response, name


INLINE_SCRIPT = re.compile(r"<script(?![^>]*\bsrc=)[^>]*>", re.I)
INLINE_STYLE = re.compile(r"<style\b|\sstyle\s*=|\son[a-z]+\s*=|javascript:", re.I)
# The downloadable report is one file opened from disk, its script and styles inline by design;
# it is served as an attachment, never shown under the site's policy.
STANDALONE = {"modeling/report_standalone.html"}


TEMPLATES = sorted(
    str(path.relative_to(ROOT / "templates")) for path in (ROOT / "templates").rglob("*.html")
)


@pytest.mark.parametrize("template", [name for name in TEMPLATES if name not in STANDALONE])
def test_no_template_holds_inline_script_style_or_event_handlers(template):
    text = (ROOT / "templates" / template).read_text()
    assert not INLINE_SCRIPT.search(text), "move the script into a module under static/"
    assert not INLINE_STYLE.search(text), "move the style or handler into static/"
