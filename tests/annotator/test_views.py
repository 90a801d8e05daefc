"""The annotator's and the researcher's pages: roles, blindness, forms and downloads."""

import re

import pytest
from django.test import Client

from annotator import selectors, services
from annotator.guidelines import render_guidelines
from annotator.models import Adjudication, Assignment, Submission


def client_for(user=None):
    client = Client()
    if user:
        client.force_login(user)
    return client


@pytest.fixture
def demo(annotated_demo):
    from django.contrib.auth.models import User

    return {
        "study": annotated_demo,
        "a1": User.objects.get(username="annotator1"),
        "a2": User.objects.get(username="annotator2"),
        "researcher": User.objects.get(username="researcher"),
    }


PAGES = [
    "/annotate/ofai-tube/",
    "/annotate/ofai-tube/m/m1/",
]
RESEARCHER_PAGES = [
    "/annotate/ofai-tube/agreement/",
    "/annotate/ofai-tube/manage/",
    "/annotate/ofai-tube/export/annotations.csv",
    "/annotate/ofai-tube/export/linguistic.csv",
    "/annotate/ofai-tube/export/agreement.json",
]


@pytest.mark.parametrize("url", PAGES + RESEARCHER_PAGES)
def test_anonymous_is_sent_to_login(demo, url):
    response = client_for().get(url)
    assert response.status_code == 302 and "/accounts/login/" in response["Location"]


@pytest.mark.parametrize("url", RESEARCHER_PAGES)
def test_annotator_cannot_open_researcher_pages(demo, url):
    response = client_for(demo["a1"]).get(url)
    assert (
        response.status_code == 403
        and "is for <strong>a researcher</strong>" in response.content.decode()
    )


@pytest.mark.parametrize("url", RESEARCHER_PAGES)
def test_researcher_opens_researcher_pages(demo, url):
    assert client_for(demo["researcher"]).get(url).status_code == 200


def test_progress_page_shows_the_states(demo):
    services.submission_reopen(
        annotator=demo["a1"], monologue=demo["study"].monologues.get(slug="m2"), by=None
    )
    html = client_for(demo["a1"]).get("/annotate/ofai-tube/").content.decode()
    assert html.count("Submitted") == 3 and "In progress" in html


def test_monologue_page_carries_only_the_users_own_mentions(demo):
    response = client_for(demo["a2"]).get("/annotate/ofai-tube/m/m1/")
    data = response.context["data"]
    own = set(
        demo["a2"].mentions.filter(utterance__monologue__slug="m1").values_list("id", flat=True)
    )
    assert {m["id"] for m in data["initial"]["mentions"]} == own
    assert data["initial"]["state"] == "submitted"
    html = response.content.decode()
    assert 'id="annotator-data"' in html and "onclick" not in html and "style=" not in html


def test_monologue_page_draws_the_scene_in_its_own_pixels(demo):
    scene = demo["study"].scene
    html = client_for(demo["a1"]).get("/annotate/ofai-tube/m/m1/").content.decode()
    assert f'viewBox="0 0 {scene.width} {scene.height}"' in html
    first = demo["study"].scene_objects.order_by("order").first()
    x, y = first.polygon[0]
    assert f'data-object="{first.id}" points="{x * scene.width:.1f},{y * scene.height:.1f} ' in html


def test_unassigned_monologue_page_is_404(demo):
    services.annotation_settings_update(
        study=demo["study"], max_topics=2, assignment_mode="explicit"
    )
    services.assignments_replace(study=demo["study"], pairs=[])
    assert client_for(demo["a1"]).get("/annotate/ofai-tube/m/m1/").status_code == 404
    Assignment.objects.create(
        annotator=demo["a1"], monologue=demo["study"].monologues.get(slug="m1")
    )
    assert client_for(demo["a1"]).get("/annotate/ofai-tube/m/m1/").status_code == 200
    html = client_for(demo["a1"]).get("/annotate/ofai-tube/").content.decode()
    assert "Monologue 1" in html and "Monologue 2" not in html


def test_agreement_page_shows_kappa_and_disagreements_with_spans(demo):
    response = client_for(demo["researcher"]).get(
        "/annotate/ofai-tube/agreement/", {"monologue": "m1", "object": "learner"}
    )
    html = response.content.decode()
    assert 'id="kappa-overall"' in html and "0.37" in html
    items = response.context["items"]
    assert [(i["utterance"], i["labels"]["annotator3"]) for i in items] == [(1, "N")]
    assert 'data-annotator="annotator1"' in html and '<span class="seg-linked">You</span>' in html


def test_agreement_page_reads_the_annotations_once(demo, django_assert_num_queries):
    client = client_for(demo["researcher"])
    client.get("/annotate/ofai-tube/agreement/")
    # Session, user, roles, the user's access to the study, study; the utterances, monologues, submissions, object slugs,
    # mentions and their objects, gold and rejected suggestions, each once for the items, the
    # spans, the kappas and the priming figures; the filters' monologues and objects, the
    # history (47 when each of those read the annotations again); the cues' counting sources
    # (the demo has none, so nothing more of cues) and the cue decisions' history.
    with django_assert_num_queries(18):
        response = client.get("/annotate/ofai-tube/agreement/")
    assert response.status_code == 200 and len(response.context["items"]) > 0


def test_adjudication_form_records_gold_and_rejects_bad_input(demo):
    client = client_for(demo["researcher"])
    item = {
        "monologue": "m1",
        "utterance": "1",
        "object": "learner",
        "status": "M",
        "query": "monologue=m1",
    }
    response = client.post("/annotate/ofai-tube/agreement/adjudicate/", item)
    assert response.status_code == 302 and response["Location"].endswith("?monologue=m1")
    gold = Adjudication.objects.get()
    assert (gold.status, gold.decided_by) == ("M", demo["researcher"])
    response = client.post(
        "/annotate/ofai-tube/agreement/adjudicate/", {**item, "status": "X"}, follow=True
    )
    assert "Select a valid choice" in response.content.decode()
    response = client.post(
        "/annotate/ofai-tube/agreement/adjudicate/", {**item, "utterance": "9"}, follow=True
    )
    assert "No such utterance" in response.content.decode()
    assert Adjudication.objects.count() == 1
    assert (
        client_for(demo["a1"]).post("/annotate/ofai-tube/agreement/adjudicate/", item).status_code
        == 403
    )
    assert Adjudication.objects.count() == 1


def test_accept_majority_button(demo):
    response = client_for(demo["researcher"]).post(
        "/annotate/ofai-tube/agreement/majority/", follow=True
    )
    assert "Gold set from the majority" in response.content.decode()
    assert Adjudication.objects.count() == 128  # three annotators: every item has a majority


def test_manage_page_settings_assignments_and_reopen(demo):
    client = client_for(demo["researcher"])
    response = client.post(
        "/annotate/ofai-tube/manage/", {"max_topics": "0", "assignment_mode": "explicit"}
    )
    assert "Ensure this value is greater than or equal to 1" in response.content.decode()
    response = client.post(
        "/annotate/ofai-tube/manage/", {"max_topics": "3", "assignment_mode": "explicit"}
    )
    assert response.status_code == 302, response.content.decode()
    assert demo["study"].annotation_settings.max_topics == 3
    m1 = demo["study"].monologues.get(slug="m1")
    client.post("/annotate/ofai-tube/manage/assignments/", {"pair": [f"{demo['a1'].id}:{m1.id}"]})
    assert list(Assignment.objects.values_list("annotator", "monologue")) == [
        (demo["a1"].id, m1.id)
    ]
    response = client.post("/annotate/ofai-tube/manage/assignments/", {"pair": ["x"]}, follow=True)
    assert "Bad assignment" in response.content.decode()
    submission = Submission.objects.get(annotator=demo["a1"], monologue=m1)
    client.post("/annotate/ofai-tube/manage/reopen/", {"submission": submission.id})
    submission.refresh_from_db()
    assert submission.state == "in_progress" and submission.reopened_by == demo["researcher"]
    response = client.post(
        "/annotate/ofai-tube/manage/reopen/", {"submission": submission.id}, follow=True
    )
    assert "Only a submitted monologue" in response.content.decode()


def test_home_page_links_by_role(demo):
    assert "/annotate/ofai-tube/" in client_for(demo["a1"]).get("/").content.decode()
    html = client_for(demo["researcher"]).get("/").content.decode()
    assert "/annotate/ofai-tube/agreement/" in html


def test_guidelines_are_rendered_from_markdown_with_html_escaped():
    html = render_guidelines(
        "# Rules\n\n1. **Underline** *every* `it`\n2. <script>alert(1)</script>\n\n- a\n- b\n\nPlain & text"
    )
    assert "<h3>Rules</h3>" in html
    assert "<ol>\n<li><strong>Underline</strong> <em>every</em> <code>it</code></li>" in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html and "<script>" not in html
    assert "<ul>\n<li>a</li>\n<li>b</li>\n</ul>" in html
    assert "<p>Plain &amp; text</p>" in html


def test_researcher_pages_work_before_anything_is_submitted(small_study, researcher):
    client = client_for(researcher)
    html = client.get("/annotate/small/agreement/").content.decode()
    assert "At least two annotators must submit a monologue." in html
    assert "No items to show." in html
    csv_text = client.get("/annotate/small/export/linguistic.csv").content.decode()
    assert csv_text.strip() == "monologue,utterance,object,N,M,T"
    annotations = client.get("/annotate/small/export/annotations.csv").content.decode()
    assert (
        annotations.strip()
        == "monologue,utterance,annotator,start,end,text,objects,topic,unsure,note,suggested"
    )
    assert client.get("/annotate/small/manage/").status_code == 200


# --- Researchers' forms: what is not an id is a message on the page, never a 500 -----------

NOT_IDS = ["abc", "1.5", "-1", "0", "9" * 30, "9" * 5000, "1\x00", " "]


@pytest.fixture
def small_researcher(small_study, researcher):
    return client_for(researcher)


def page_messages(response) -> list[str]:
    return [str(message) for message in response.context["messages"]]


@pytest.mark.parametrize("value", NOT_IDS)
def test_reopen_with_a_submission_id_that_is_not_one_says_so(small_researcher, value):
    response = small_researcher.post(
        "/annotate/small/manage/reopen/", {"submission": value}, follow=True
    )
    assert response.status_code == 200
    assert page_messages(response) in (
        ["No such submission in this study."],
        ["This field is required."],
        ["Null characters are not allowed."],
    )


def test_reopen_of_another_studys_submission_says_so(small_study, small_researcher):
    from django.utils import timezone

    from tests.annotator.factories import SubmissionFactory

    other = SubmissionFactory(state=Submission.State.SUBMITTED, submitted_at=timezone.now())
    response = small_researcher.post(
        "/annotate/small/manage/reopen/", {"submission": other.pk}, follow=True
    )
    assert page_messages(response) == ["No such submission in this study."]
    other.refresh_from_db()
    assert other.state == Submission.State.SUBMITTED


@pytest.mark.parametrize(
    "value", ["x", "1:2:3", "a:b", ":", f"{'9' * 30}:1", f"1:{'9' * 5000}", "1\x00:2", "0:1"]
)
def test_assignments_with_a_pair_that_is_not_one_say_so(small_study, small_researcher, value):
    monologue = small_study["monologue"]
    response = small_researcher.post(
        "/annotate/small/manage/assignments/", {"pair": [f"1:{monologue.id}", value]}, follow=True
    )
    assert response.status_code == 200
    assert page_messages(response) == [f"Bad assignment {value!r}."]
    assert not Assignment.objects.exists()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"utterance": "abc"}, "Enter a whole number."),
        ({"utterance": "9" * 30}, "less than or equal to 2147483647"),
        ({"utterance": "9" * 5000}, "Enter a whole number."),
        ({"monologue": "m" * 51}, "at most 50 characters"),
        ({"object": "tube\x00"}, "Null characters are not allowed."),
    ],
)
def test_adjudicate_with_a_value_no_column_holds_says_so(small_researcher, changes, message):
    item = {"monologue": "m1", "utterance": "1", "object": "tube", "status": "M", **changes}
    response = small_researcher.post("/annotate/small/agreement/adjudicate/", item, follow=True)
    assert response.status_code == 200
    assert any(message in text for text in page_messages(response)), page_messages(response)
    assert not Adjudication.objects.exists()


def test_adjudicate_sends_the_filters_back_as_a_query_string_only(small_researcher):
    item = {"monologue": "m1", "utterance": "1", "object": "tube", "status": "M"}
    response = small_researcher.post(
        "/annotate/small/agreement/adjudicate/",
        {**item, "query": "monologue=m1&show=all\r\nSet-Cookie: x=1#//evil.example/"},
    )
    assert response.status_code == 302
    assert response["Location"] == (
        "/annotate/small/agreement/?monologue=m1&show=all%0D%0ASet-Cookie%3A+x%3D1%23%2F%2Fevil.example%2F"
    )
    assert Adjudication.objects.get().status == "M"


def test_agreement_page_names_the_objects_of_the_per_object_kappa_by_their_labels(demo):
    html = client_for(demo["researcher"]).get("/annotate/ofai-tube/agreement/").content.decode()
    table = html.split("<h3>Per object</h3>", 1)[1].split("</table>", 1)[0]
    headers = re.findall(r'<th scope="col" class="num">([^<]*)</th>', table)
    objects = demo["study"].scene_objects.order_by("order")
    assert headers == [o.label for o in objects]
    assert "Learner" in headers and "learner" not in headers
    summary = selectors.agreement_summary(study=demo["study"])
    learner = re.search(r'<td class="num" data-object="learner">([^<]*)</td>', table).group(1)
    assert learner == f"{summary['per_object']['learner']:.3f}"
