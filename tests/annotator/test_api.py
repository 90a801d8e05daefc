"""The annotation API: shapes, every validation rule as a 400, roles and blindness."""

import json

import pytest
from django.urls import get_resolver, reverse
from django.urls.converters import IntConverter, SlugConverter
from rest_framework.test import APIClient
from rest_framework.views import APIView

from annotator import services
from annotator.models import Mention
from core.bodies import MAX_BODY_BYTES
from tests.annotator.factories import MentionFactory
from tests.factories import UserFactory

CREATE = "/api/annotator/mentions/"


def client_for(user=None, csrf=False):
    client = APIClient(enforce_csrf_checks=csrf)
    if user:
        client.force_login(user)
    return client


def body(s, start=5, end=13, **kw):
    text = kw.pop("text", s["u1"].text[start:end])
    return {
        "utterance": s["u1"].id,
        "start": start,
        "end": end,
        "text": text,
        "objects": [s["tube"].id],
        **kw,
    }


def test_create_relink_topic_delete_and_list(small_study, annotator):
    client = client_for(annotator)
    response = client.post(CREATE, body(small_study), format="json")
    assert response.status_code == 201, response.content
    mention = response.json()["mention"]
    assert mention["text"] == "the tube" and mention["objects"] == [small_study["tube"].id]
    assert response.json()["can_undo"] == 1
    url = f"/api/annotator/mentions/{mention['id']}/"
    response = client.patch(
        url, {"is_topic": True, "objects": [small_study["box"].id]}, format="json"
    )
    assert response.status_code == 200
    assert response.json()["mention"]["is_topic"] is True
    listing = client.get(
        f"/api/annotator/monologues/{small_study['monologue'].id}/mentions/"
    ).json()
    assert listing["state"] == "in_progress"
    assert [m["objects"] for m in listing["mentions"]] == [[small_study["box"].id]]
    assert client.delete(url).status_code == 204
    assert Mention.objects.count() == 0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"start": -1, "text": "x"}, "outside the text"),
        ({"end": 99, "text": "x"}, "outside the text"),
        ({"start": 9, "end": 5, "text": "x"}, "must start before it ends"),
        ({"text": "the tubes"}, "not 'the tubes'"),
        ({"objects": []}, "at least one object"),
        ({"objects": [987654]}, "Unknown object"),
        ({"start": 9, "end": 17, "text": "tube and"}, "overlaps 'the tube' partly"),
    ],
)
def test_create_rejections_are_400_with_a_message_and_change_nothing(
    small_study, annotator, changes, message
):
    client = client_for(annotator)
    assert client.post(CREATE, body(small_study), format="json").status_code == 201
    response = client.post(CREATE, {**body(small_study), **changes}, format="json")
    assert response.status_code == 400
    assert message in response.json()["detail"]
    assert Mention.objects.count() == 1


def test_create_with_malformed_fields_is_400(small_study, annotator):
    response = client_for(annotator).post(
        CREATE, {"utterance": "one", "start": "x", "objects": "tube"}, format="json"
    )
    assert response.status_code == 400
    assert {"utterance", "start", "end", "text", "objects"} <= set(response.json())


def test_undo_redo_endpoints_return_the_state(small_study, annotator):
    client = client_for(annotator)
    client.post(CREATE, body(small_study), format="json")
    monologue = small_study["monologue"].id
    undone = client.post(f"/api/annotator/monologues/{monologue}/undo/").json()
    assert (undone["mentions"], undone["can_undo"], undone["can_redo"]) == ([], 0, 1)
    redone = client.post(f"/api/annotator/monologues/{monologue}/redo/").json()
    assert len(redone["mentions"]) == 1 and redone["can_redo"] == 0
    response = client.post(f"/api/annotator/monologues/{monologue}/redo/")
    assert response.status_code == 400 and response.json()["detail"] == "Nothing to redo."


def test_checks_and_submit(small_study, annotator):
    client = client_for(annotator)
    client.post(CREATE, body(small_study), format="json")
    for start, end in ((21, 24), (28, 35)):
        client.post(CREATE, body(small_study, start, end, is_topic=True), format="json")
    client.post(CREATE, body(small_study, 0, 4, is_topic=True), format="json")
    monologue = small_study["monologue"].id
    services.annotation_settings_update(
        study=small_study["study"], max_topics=2, assignment_mode="everyone"
    )
    u2 = small_study["u2"]
    client.post(
        CREATE, {**body(small_study, 10, 12), "utterance": u2.id, "text": "it"}, format="json"
    )
    checks = client.get(f"/api/annotator/monologues/{monologue}/checks/").json()
    assert checks["missing_topic"] == [{"utterance": 2, "text": "Now close it."}]
    assert checks["too_many_topics"][0]["topics"] == 3
    submitted = client.post(f"/api/annotator/monologues/{monologue}/submit/").json()
    assert submitted["state"] == "submitted"
    response = client.post(CREATE, body(small_study, 31, 34), format="json")
    assert response.status_code == 400 and "read-only" in response.json()["detail"]


def test_anonymous_is_refused_everywhere(small_study):
    client = client_for()
    monologue = small_study["monologue"].id
    assert client.post(CREATE, body(small_study), format="json").status_code in (401, 403)
    assert client.get(f"/api/annotator/monologues/{monologue}/mentions/").status_code in (401, 403)
    assert client.get("/api/annotator/studies/small/agreement/").status_code in (401, 403)


def test_researcher_without_annotator_role_cannot_annotate(small_study, researcher):
    response = client_for(researcher).post(CREATE, body(small_study), format="json")
    assert response.status_code == 403


def test_annotator_never_sees_or_touches_another_annotators_mentions(
    small_study, annotator, other_annotator
):
    theirs = MentionFactory(
        annotator=other_annotator,
        utterance=small_study["u1"],
        start=5,
        end=13,
        objects=[small_study["tube"]],
    )
    client = client_for(annotator)
    url = f"/api/annotator/mentions/{theirs.id}/"
    assert client.patch(url, {"is_topic": True}, format="json").status_code == 404
    assert client.delete(url).status_code == 404
    listing = client.get(f"/api/annotator/monologues/{small_study['monologue'].id}/mentions/")
    assert listing.json()["mentions"] == []
    assert Mention.objects.get().is_topic is False


def test_unassigned_monologue_is_404_in_explicit_mode(small_study, annotator):
    services.annotation_settings_update(
        study=small_study["study"], max_topics=2, assignment_mode="explicit"
    )
    services.assignments_replace(study=small_study["study"], pairs=[])
    client = client_for(annotator)
    monologue = small_study["monologue"].id
    assert client.get(f"/api/annotator/monologues/{monologue}/mentions/").status_code == 404
    assert client.post(CREATE, body(small_study), format="json").status_code == 404
    assert client.post(f"/api/annotator/monologues/{monologue}/undo/").status_code == 404


def test_every_write_to_an_unassigned_monologue_is_404_and_names_nothing(small_study, annotator):
    # The mention was made while the monologue was assigned; then the assignment went away.
    mine = MentionFactory(
        annotator=annotator, utterance=small_study["u1"], start=5, end=13, objects=[]
    )
    services.annotation_settings_update(
        study=small_study["study"], max_topics=2, assignment_mode="explicit"
    )
    services.assignments_replace(study=small_study["study"], pairs=[])
    client = client_for(annotator)
    monologue = small_study["monologue"].id
    span = {key: body(small_study)[key] for key in ("utterance", "start", "end", "text")}
    answers = [
        client.patch(f"/api/annotator/mentions/{mine.id}/", {"is_topic": True}, format="json"),
        client.delete(f"/api/annotator/mentions/{mine.id}/"),
        client.post("/api/annotator/suggestions/rejections/", span, format="json"),
        client.post(f"/api/annotator/monologues/{monologue}/redo/"),
        client.post(f"/api/annotator/monologues/{monologue}/submit/"),
    ]
    assert [answer.status_code for answer in answers] == [404] * 5
    assert not any("assigned" in answer.json()["detail"] for answer in answers)
    assert Mention.objects.get().is_topic is False


def test_agreement_and_adjudication_api_are_for_researchers_only(
    small_study, annotator, researcher
):
    item = {"monologue": "m1", "utterance": 1, "object": "tube", "status": "T"}
    url = "/api/annotator/studies/small/adjudications/"
    assert client_for(annotator).post(url, item, format="json").status_code == 403
    assert client_for(annotator).get("/api/annotator/studies/small/agreement/").status_code == 403
    response = client_for(researcher).post(url, item, format="json")
    assert response.status_code == 201 and response.json()["status"] == "T"
    bad = client_for(researcher).post(url, {**item, "status": "X"}, format="json")
    assert bad.status_code == 400 and "status" in bad.json()
    missing = client_for(researcher).post(url, {**item, "object": "lamp"}, format="json")
    assert missing.status_code == 404
    agreement = client_for(researcher).get("/api/annotator/studies/small/agreement/").json()
    assert agreement["available"] is False


def test_csrf_is_enforced_for_session_clients(small_study, annotator):
    response = client_for(annotator, csrf=True).post(CREATE, body(small_study), format="json")
    assert response.status_code == 403
    assert "CSRF" in response.json()["detail"]


def test_schema_documents_the_annotator_endpoints(researcher):
    client = client_for(researcher)
    schema = client.get(reverse("schema"), {"format": "json"}).json()
    paths = schema["paths"]
    assert "/api/annotator/mentions/" in paths
    assert "/api/annotator/monologues/{id}/undo/" in paths
    assert paths["/api/annotator/mentions/"]["post"]["summary"].startswith("Underline a span")


def test_user_without_role_is_refused(small_study):
    assert (
        client_for(UserFactory()).post(CREATE, body(small_study), format="json").status_code == 403
    )


@pytest.mark.parametrize(
    ("changes", "status", "message"),
    [
        ({"objects": []}, 400, "at least one object"),
        ({"objects": [987654]}, 400, "Unknown object"),
        ({"objects": ["tube"]}, 400, "A valid integer is required"),
        ({"is_topic": "maybe"}, 400, "Must be a valid boolean"),
    ],
)
def test_update_rejections_change_nothing(small_study, annotator, changes, status, message):
    client = client_for(annotator)
    mention = client.post(CREATE, body(small_study), format="json").json()["mention"]
    response = client.patch(f"/api/annotator/mentions/{mention['id']}/", changes, format="json")
    assert response.status_code == status
    assert message in json.dumps(response.json())
    stored = Mention.objects.get()
    assert (stored.is_topic, [o.id for o in stored.objects_linked.all()]) == (
        False,
        [small_study["tube"].id],
    )


def test_relinking_onto_an_identical_span_with_that_object_is_refused(small_study, annotator):
    client = client_for(annotator)
    client.post(CREATE, body(small_study), format="json")
    other = client.post(
        CREATE, {**body(small_study), "objects": [small_study["box"].id]}, format="json"
    ).json()["mention"]
    response = client.patch(
        f"/api/annotator/mentions/{other['id']}/",
        {"objects": [small_study["tube"].id]},
        format="json",
    )
    assert response.status_code == 400
    assert "already linked to that object" in response.json()["detail"]


def test_creating_a_mention_takes_a_fixed_handful_of_queries(
    small_study, annotator, django_assert_num_queries, throttle_clock
):
    # The stopped throttle clock keeps the throttle's history in the cache however slowly the
    # test runs: expired, it is deleted on read, one statement more.
    client = client_for(annotator)
    assert client.post(CREATE, body(small_study), format="json").status_code == 201
    # Session, the user, their roles (once for the request), the utterance with its monologue,
    # study and settings; in the transaction: the submission lock, objects, overlap, the mention, its
    # objects, the history totals and the action (the test's own transaction turns
    # BEGIN/COMMIT into a savepoint); and the throttle's read and write of its history.
    with django_assert_num_queries(15):
        response = client.post(CREATE, body(small_study, start=28, end=35), format="json")
    assert response.status_code == 201, response.content
    assert response.json()["can_undo"] == 2


# --- Bodies and fields: within their limits or refused with 400, 413 or 415, never a 500 -----

DEEP = b"[" * 1000 + b"]" * 1000
LARGE = b'{"pad": "' + b"x" * (MAX_BODY_BYTES + 1) + b'"}'
SAMPLE_ARGUMENTS = {IntConverter: 1, SlugConverter: "small"}


def api_endpoints() -> list[tuple[str, str, dict]]:
    """(URL name, method, sample kwargs) of every DRF view of the annotator app."""
    found = []
    for pattern in get_resolver().namespace_dict["annotator"][1].url_patterns:
        view = getattr(pattern.callback, "cls", None)
        if view is None or not issubclass(view, APIView):
            continue
        kwargs = {
            name: SAMPLE_ARGUMENTS[type(converter)]
            for name, converter in pattern.pattern.converters.items()
        }
        found += [
            (pattern.name, method, kwargs)
            for method in ("get", "post", "put", "patch", "delete")
            if hasattr(view, method)
        ]
    return found


ENDPOINTS = api_endpoints()


def test_the_endpoints_are_found():
    names = {name for name, _, _ in ENDPOINTS}
    assert {"api-mention-create", "api-mention", "api-adjudicate", "api-agreement"} <= names
    assert len(ENDPOINTS) == 16


@pytest.fixture
def superuser(db):
    """Holds every role, so that each endpoint reaches its body."""
    return UserFactory(is_superuser=True, is_staff=True)


@pytest.mark.parametrize(
    ("name", "method", "kwargs"), ENDPOINTS, ids=[f"{n}-{m}" for n, m, _ in ENDPOINTS]
)
@pytest.mark.parametrize(
    ("raw", "answer", "reason"),
    [(DEEP, 400, "nested more than 16 levels"), (LARGE, 413, "larger than 262144 bytes")],
    ids=["deep", "large"],
)
def test_every_endpoint_refuses_a_deep_or_large_body(
    small_study, superuser, name, method, kwargs, raw, answer, reason
):
    url = reverse(f"annotator:{name}", kwargs=kwargs)
    response = client_for(superuser).generic(method.upper(), url, raw, "application/json")
    assert response.status_code == answer, response.content
    assert reason in response.json()["detail"]
    # Without a session the body is not read: the credentials are refused first.
    assert client_for().generic(method.upper(), url, raw, "application/json").status_code == 403


@pytest.mark.parametrize(
    ("name", "method", "kwargs"), ENDPOINTS, ids=[f"{n}-{m}" for n, m, _ in ENDPOINTS]
)
def test_every_endpoint_takes_json_only(small_study, superuser, name, method, kwargs):
    url = reverse(f"annotator:{name}", kwargs=kwargs)
    response = client_for(superuser).generic(
        method.upper(), url, "a=1", "application/x-www-form-urlencoded"
    )
    assert response.status_code == 415


@pytest.mark.parametrize(
    ("changes", "field", "message"),
    [
        ({"utterance": 10**30}, "utterance", "less than or equal to 9223372036854775807"),
        ({"utterance": 0}, "utterance", "greater than or equal to 1"),
        ({"start": 2**31}, "start", "less than or equal to 2147483647"),
        ({"end": 10**30}, "end", "less than or equal to 2147483647"),
        ({"objects": [10**30]}, "objects", "less than or equal to 9223372036854775807"),
        ({"objects": list(range(1, 102))}, "objects", "no more than 100 elements"),
        ({"text": "tube\x00"}, "text", "Null characters are not allowed."),
        ({"text": "tube\ud800"}, "text", "Surrogate characters are not allowed"),
        ({"text": "x" * 10_001}, "text", "no more than 10000 characters"),
    ],
)
def test_create_with_a_value_no_column_holds_is_400(
    small_study, annotator, changes, field, message
):
    # json.dumps writes a lone surrogate as the escape "\ud800", as a hostile client would.
    raw = json.dumps({**body(small_study), **changes})
    response = client_for(annotator).post(CREATE, raw, content_type="application/json")
    assert response.status_code == 400, response.content
    assert message in json.dumps(response.json()[field])
    assert not Mention.objects.exists()


def test_update_with_object_ids_no_column_holds_is_400(small_study, annotator):
    mention = MentionFactory(annotator=annotator, utterance=small_study["u1"])
    for objects in ([10**30], list(range(1, 102))):
        response = client_for(annotator).patch(
            f"/api/annotator/mentions/{mention.id}/", {"objects": objects}, format="json"
        )
        assert response.status_code == 400 and "objects" in response.json()


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"utterance": 10**30}, "utterance"),
        ({"utterance": 2**31}, "utterance"),
        ({"monologue": "m" * 51}, "monologue"),
        ({"object": "o" * 51}, "object"),
        ({"monologue": "m1\x00"}, "monologue"),
        ({"note": "n" * 201}, "note"),
        ({"note": "a\x00b"}, "note"),
    ],
)
def test_adjudication_with_a_value_no_column_holds_is_400(small_study, researcher, changes, field):
    item = {"monologue": "m1", "utterance": 1, "object": "tube", "status": "M", **changes}
    response = client_for(researcher).post(
        "/api/annotator/studies/small/adjudications/", item, format="json"
    )
    assert response.status_code == 400, response.content
    assert field in response.json()


# --- Offsets count code points -------------------------------------------------------------

EMOJI_TEXT = "Take the 👍🏽 tube e\u0301 and then the box"


def test_offsets_count_code_points_not_utf16_units(small_study, annotator):
    """👍🏽 is two code points and four UTF-16 units; é here is e and U+0301, two of either."""
    utterance = small_study["u1"]
    utterance.text = EMOJI_TEXT
    utterance.save()
    client = client_for(annotator)
    start = EMOJI_TEXT.index("tube")
    assert start == 12
    response = client.post(CREATE, body(small_study, start, start + 4), format="json")
    assert response.status_code == 201, response.content
    assert response.json()["mention"] | {"id": 0} == {
        "id": 0,
        "utterance": utterance.id,
        "start": 12,
        "end": 16,
        "text": "tube",
        "is_topic": False,
        "note": "",
        "is_unsure": False,
        "suggested": False,
        "objects": [small_study["tube"].id],
    }
    # The same word counted in UTF-16 units, as the page did before it converted its offsets.
    units = len(EMOJI_TEXT[:start].encode("utf-16-le")) // 2
    response = client.post(CREATE, body(small_study, units, units + 4, text="tube"), format="json")
    assert response.status_code == 400
    assert response.json()["detail"].startswith("The text at 14..18 is 'be e', not 'tube'")
    accent = EMOJI_TEXT.index("e\u0301")
    response = client.post(CREATE, body(small_study, accent, accent + 2), format="json")
    assert response.status_code == 201
    assert response.json()["mention"]["text"] == "e\u0301"
