"""The study's life cycle (draft, live, closed), its page, and what participants see in each state."""

import pytest
from django.urls import reverse

from studies.lifecycle import LifecycleRefused, study_close, study_launch, study_reopen
from studies.models import Study
from survey.models import Participant, State
from tests.factories import AnnotatorFactory, ResearcherFactory, StudyFactory
from tests.studies.builder_material import clean_study
from tests.survey.factories import Walker, prolific_codes

pytestmark = pytest.mark.django_db

PROLIFIC = "?PROLIFIC_PID=5f0a1b2c3d&STUDY_ID=st1&SESSION_ID=se1"
MTURK = "?workerId=A1B2C3&assignmentId=ASG1&hitId=HIT1&turkSubmitTo=https://workersandbox.mturk.com"
MTURK_PREVIEW = "?assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&hitId=HIT1"


def status_of(study) -> str:
    return Study.objects.values_list("status", flat=True).get(pk=study.pk)


def set_status(study, status: str):
    Study.objects.filter(pk=study.pk).update(status=status)
    study.status = status
    return study


# The services.


def test_new_studies_are_drafts():
    assert Study.objects.create(slug="fresh", title="Fresh").status == Study.DRAFT


def test_a_clean_draft_launches_and_the_launch_is_recorded():
    study = clean_study()
    researcher = ResearcherFactory()
    study_launch(study=study, user=researcher)
    assert study.status == status_of(study) == Study.LIVE
    change = study.changes.get()
    assert (change.user, change.what) == (researcher, "Launched the study.")


def test_a_draft_with_errors_does_not_launch_and_the_errors_are_listed():
    study = clean_study(consent_text="")
    study.distractors.all().delete()
    with pytest.raises(LifecycleRefused) as refused:
        study_launch(study=study)
    assert refused.value.problems == [
        "The study cannot be launched: fix these first.",
        "The attention check needs at least one distractor scene.",
        "The study has no consent text for participants.",
    ]
    assert status_of(study) == Study.DRAFT
    assert not study.changes.exists()


def test_warnings_do_not_block_launching():
    study = clean_study()
    study.guidelines = ""
    study.save()
    study_launch(study=study)
    assert status_of(study) == Study.LIVE


@pytest.mark.parametrize(
    ("status", "message"),
    [
        ("live", "The study is live already."),
        ("closed", "The study is closed: reopen it instead of launching it."),
    ],
)
def test_only_a_draft_launches(status, message):
    study = clean_study(status=status)
    with pytest.raises(LifecycleRefused, match=message):
        study_launch(study=study)
    assert status_of(study) == status


def test_a_live_study_closes_and_reopens():
    study = clean_study(status="live")
    study_close(study=study)
    assert status_of(study) == Study.CLOSED
    study_reopen(study=study)
    assert status_of(study) == Study.LIVE
    assert [c.what for c in study.changes.order_by("id")] == [
        "Closed the study.",
        "Reopened the study.",
    ]


@pytest.mark.parametrize("status", ["draft", "closed"])
def test_only_a_live_study_closes(status):
    study = clean_study(status=status)
    with pytest.raises(LifecycleRefused, match=r"Only a live study can be closed\."):
        study_close(study=study)
    assert status_of(study) == status


@pytest.mark.parametrize("status", ["draft", "live"])
def test_only_a_closed_study_reopens(status):
    study = clean_study(status=status)
    with pytest.raises(LifecycleRefused, match=r"Only a closed study can be reopened\."):
        study_reopen(study=study)
    assert status_of(study) == status


def test_a_closed_study_whose_material_broke_does_not_reopen():
    study = clean_study(status="closed")
    study.scene_objects.all().delete()
    with pytest.raises(LifecycleRefused) as refused:
        study_reopen(study=study)
    assert refused.value.problems[0] == "The study cannot be reopened: fix these first."
    assert "The scene has no objects to click." in refused.value.problems
    assert status_of(study) == Study.CLOSED


def test_a_service_acts_on_the_stored_status_not_a_stale_copy():
    study = clean_study(status="live")
    stale = Study.objects.get(pk=study.pk)
    study_close(study=study)
    with pytest.raises(LifecycleRefused, match=r"Only a live study can be closed\."):
        study_close(study=stale)


# The study's page and its buttons, per role.


def test_the_study_page_shows_status_readiness_and_every_part(client):
    study = clean_study(consent_text="")
    study.guidelines = ""
    study.save()
    client.force_login(ResearcherFactory())
    response = client.get(reverse("study-page", args=[study.slug]))
    assert response.status_code == 200
    page = response.content.decode()
    assert 'data-status="draft"' in page
    edit = f"/studies/{study.slug}/edit/"
    error = page.index(f'<a href="{edit}">The study has no consent text for participants.</a>')
    warning = page.index(f'<a href="{edit}">The study has no annotation guidelines')
    assert error < warning
    assert "disabled" in page.split("Launch</button>")[0].rsplit("<button", 1)[1]
    for url in [
        f"/studies/{study.slug}/scene/",
        f"/studies/{study.slug}/objects/",
        f"/studies/{study.slug}/monologues/",
        f"/studies/{study.slug}/distractors/",
        f"/survey/{study.slug}/settings/",
        reverse("annotator:manage", args=[study.slug]),
        reverse("survey:dashboard", args=[study.slug]),
        reverse("modeling:study", args=[study.slug]),
        reverse("survey:test-run", args=[study.slug]),
    ]:
        assert f'href="{url}"' in page, url
    assert "Preview as participant" in page


def test_a_clean_study_page_says_ready_and_offers_launch(client):
    study = clean_study()
    client.force_login(ResearcherFactory())
    page = client.get(reverse("study-page", args=[study.slug])).content.decode()
    assert "Nothing to fix." in page
    assert f'action="{reverse("study-launch", args=[study.slug])}"' in page


@pytest.mark.parametrize(
    ("status", "button", "url_name"),
    [("live", "Close", "study-close"), ("closed", "Reopen", "study-reopen")],
)
def test_the_study_page_offers_the_next_step(client, status, button, url_name):
    study = clean_study(status=status)
    client.force_login(ResearcherFactory())
    page = client.get(reverse("study-page", args=[study.slug])).content.decode()
    assert f'action="{reverse(url_name, args=[study.slug])}"' in page
    assert f">{button}</button>" in page


def test_launching_from_the_page_redirects_back_with_a_message(client):
    study = clean_study()
    client.force_login(ResearcherFactory())
    response = client.post(reverse("study-launch", args=[study.slug]), follow=True)
    assert response.redirect_chain == [(reverse("study-page", args=[study.slug]), 302)]
    assert "The study is live: participants can take part now." in response.content.decode()
    assert status_of(study) == Study.LIVE


def test_a_refused_launch_shows_why_and_changes_nothing(client):
    study = clean_study()
    study.distractors.all().delete()
    client.force_login(ResearcherFactory())
    response = client.post(reverse("study-launch", args=[study.slug]))
    assert response.status_code == 400
    page = response.content.decode()
    assert "The study cannot be launched: fix these first." in page
    assert "The attention check needs at least one distractor scene." in page
    assert status_of(study) == Study.DRAFT


@pytest.mark.parametrize(
    ("url_name", "status"),
    [("study-launch", "draft"), ("study-close", "live"), ("study-reopen", "closed")],
)
def test_only_researchers_change_the_status(client, url_name, status):
    study = clean_study(status=status)
    url = reverse(url_name, args=[study.slug])
    response = client.post(url)
    assert response.status_code == 302
    assert response["Location"].startswith(reverse("login"))
    client.force_login(AnnotatorFactory())
    assert client.post(url).status_code == 403
    assert status_of(study) == status
    client.force_login(ResearcherFactory())
    assert client.get(url).status_code == 405
    assert client.post(url).status_code == 302
    assert status_of(study) != status


def test_only_researchers_see_the_study_page(client):
    study = clean_study()
    url = reverse("study-page", args=[study.slug])
    assert client.get(url)["Location"] == f"{reverse('login')}?next={url}"
    client.force_login(AnnotatorFactory())
    assert client.get(url).status_code == 403
    assert client.get(reverse("study-page", args=["no-such-study"])).status_code == 403
    client.force_login(ResearcherFactory())
    assert client.get(reverse("study-page", args=["no-such-study"])).status_code == 404


def test_the_home_page_lists_studies_with_status_and_a_new_study_button(client):
    draft = StudyFactory(status="draft", title="Draft one")
    live = StudyFactory(status="live", title="Live one")
    client.force_login(ResearcherFactory())
    page = client.get(reverse("home")).content.decode()
    assert f'<a href="{reverse("study-page", args=[draft.slug])}">Draft one</a>' in page
    assert f'<a href="{reverse("study-page", args=[live.slug])}">Live one</a>' in page
    assert 'data-status="draft">Draft</span>' in page
    assert 'data-status="live">Live</span>' in page
    assert 'href="/studies/new/">New study</a>' in page
    client.force_login(AnnotatorFactory())
    page = client.get(reverse("home")).content.decode()
    assert "New study" not in page
    assert reverse("study-page", args=[draft.slug]) not in page


# What participants see.


def entry(client, study, query=""):
    return client.get(reverse("survey:entry", args=[study.slug]) + query)


def test_a_live_study_shows_its_consent_form(client, demo_study):
    assert 'name="entry"' in entry(client, demo_study).content.decode()


@pytest.mark.parametrize(
    ("status", "code", "heading"),
    [("draft", 503, "This study is not open yet"), ("closed", 200, "This study is closed")],
)
def test_a_direct_newcomer_to_a_study_not_live_is_told_so(
    client, demo_study, status, code, heading
):
    set_status(demo_study, status)
    response = entry(client, demo_study)
    assert response.status_code == code
    page = response.content.decode()
    assert f"<h1>{heading}</h1>" in page
    assert 'name="entry"' not in page
    assert "You may close this page." in page


@pytest.mark.parametrize("status", ["draft", "closed"])
def test_a_prolific_newcomer_is_asked_to_return_the_study_on_prolific(client, demo_study, status):
    set_status(demo_study, status)
    page = entry(client, demo_study, PROLIFIC).content.decode()
    assert 'data-platform="prolific"' in page
    assert "Please <strong>return</strong> this study on Prolific" in page
    assert 'href="https://app.prolific.com/"' in page
    assert 'name="entry"' not in page
    assert not Participant.objects.exists()


@pytest.mark.parametrize("status", ["draft", "closed"])
def test_an_mturk_worker_is_asked_to_return_the_hit_and_nothing_submits(client, demo_study, status):
    set_status(demo_study, status)
    page = entry(client, demo_study, MTURK).content.decode()
    assert 'data-platform="mturk"' in page
    assert "Please <strong>return</strong> this HIT" in page
    assert "<form" not in page.split("<main")[1]
    assert not Participant.objects.exists()


@pytest.mark.parametrize(
    ("status", "text"),
    [("draft", "not open yet: please do not accept"), ("closed", "closed and takes no new")],
)
def test_the_mturk_preview_of_a_study_not_live_says_do_not_accept(client, demo_study, status, text):
    set_status(demo_study, status)
    page = entry(client, demo_study, MTURK_PREVIEW).content.decode()
    assert text in page
    assert "Accept the HIT to begin." not in page
    assert "<form" not in page.split("<main")[1]


@pytest.mark.parametrize("status", ["draft", "live", "closed"])
def test_a_researchers_preview_works_at_every_stage(client, demo_study, status):
    set_status(demo_study, status)
    client.force_login(ResearcherFactory())
    walker = Walker(demo_study, client)
    test_link = client.get(reverse("survey:test-run", args=[demo_study.slug]))["Location"]
    query = "?" + test_link.split("?", 1)[1]
    assert walker.consent(query).status_code == 302
    assert walker.participant.is_test
    assert walker.memorise().status_code == 302


def test_a_consent_form_posted_after_closing_admits_no_one(client, demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study, client)
    signed = walker.signed_entry(PROLIFIC)
    set_status(demo_study, "closed")
    response = client.post(
        reverse("survey:consent", args=[demo_study.slug]), {"entry": signed, "decision": "agree"}
    )
    page = response.content.decode()
    assert "<h1>This study is closed</h1>" in page
    assert 'data-platform="prolific"' in page
    assert not Participant.objects.exists()


def test_whoever_started_before_closing_may_finish(client, demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study, client)
    assert walker.consent(PROLIFIC).status_code == 302
    set_status(demo_study, "closed")
    # Back at the study's link, with the cookie or without it, they land on their own step.
    assert entry(client, demo_study).status_code == 302
    assert (
        entry(type(client)(), demo_study, PROLIFIC)["Location"]
        == entry(client, demo_study)["Location"]
    )
    assert walker.memorise().status_code == 302
    assert walker.listen().status_code == 302
    walker.answer_both()
    assert walker.attention().status_code == 302
    response = walker.demographics()
    assert response.status_code == 302
    assert response["Location"].startswith("https://app.prolific.com/submissions/complete?cc=")
    assert walker.refresh().state == State.COMPLETED
