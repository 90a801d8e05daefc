"""POST /api/engine/observe: results, token and session auth, and every bad input's message."""

import pytest
from django.urls import get_resolver, reverse
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient
from rest_framework.views import APIView

from core.bodies import MAX_BODY_BYTES, BoundedJSONParser
from core.roles import is_researcher, is_robot
from modeling import selectors
from modeling.engine.robot import observe
from modeling.reports.downloads import model_dict
from studies.models import SceneObject
from tests.factories import SceneObjectFactory
from tests.modeling.factories import FailedModelRunFactory

URL = "/api/engine/observe"


@pytest.fixture
def token_client(researcher):
    """A client with a researcher's token (and no run: the tests of bodies need none)."""
    client = APIClient()
    token = Token.objects.create(user=researcher)
    client.credentials(HTTP_AUTHORIZATION=f"Token {token.key}")
    return client


@pytest.fixture
def robot(finished_run, token_client):
    return token_client


@pytest.mark.django_db
def test_observe_from_the_start_tracks_every_object(robot, finished_run):
    response = robot.post(
        URL, {"run": finished_run.pk, "beliefs": None, "utterance": {"o1": "T"}}, format="json"
    )
    assert response.status_code == 200, response.content
    body = response.json()
    assert sorted(body["beliefs"]) == [f"o{k}" for k in range(1, 9)]
    assert set(body["status"].values()) <= {"I", "A", "F"}
    forms = {"I": "it", "A": "that", "F": "that o1"}
    assert body["referring_form"]["o1"] == forms[body["status"]["o1"]]
    for belief in body["beliefs"].values():
        assert sum(belief) == pytest.approx(1.0)


@pytest.mark.django_db
def test_observe_equals_the_engine_in_python(robot, finished_run):
    """The API gives what CognitiveStatusEngine gives on the run's model.json."""
    beliefs = {"o1": [0.2, 0.3, 0.5], "o2": {"I": 0.1, "A": 0.1, "F": 0.8}}
    utterance = {"o1": [0.0, 0.25, 0.75], "o3": {"N": 0.5, "M": 0.5}}
    response = robot.post(
        URL, {"run": finished_run.pk, "beliefs": beliefs, "utterance": utterance}, format="json"
    )
    expected = observe(model_dict(finished_run), beliefs, utterance)
    got = response.json()["beliefs"]
    assert sorted(got) == sorted(expected) == ["o1", "o2", "o3"]
    for obj, belief in expected.items():
        assert got[obj] == pytest.approx(belief)


@pytest.mark.django_db
def test_observe_reads_the_token_and_the_run_in_one_query(
    robot, finished_run, django_assert_num_queries
):
    beliefs = {f"o{k}": [0.2, 0.3, 0.5] for k in range(1, 9)}
    payload = {"run": finished_run.pk, "beliefs": beliefs, "utterance": {"o1": "T"}}
    # A key's first call is checked before its body is read: the token, then the run; two more
    # statements read and write the throttle's history on every call. A researcher's key (this
    # one) reads one more, whether the run's study is theirs; a robot account's does not.
    with django_assert_num_queries(5):
        assert robot.post(URL, payload, format="json").status_code == 200
    with django_assert_num_queries(4):
        response = robot.post(URL, payload, format="json")
    assert response.status_code == 200


@pytest.mark.django_db
def test_the_token_query_gives_what_the_orm_gives(
    finished_run, researcher, django_assert_num_queries
):
    token = Token.objects.create(user=researcher)
    found = selectors.token_with_robot_run(key=token.key, run=finished_run.pk)
    assert found == token and found.user == researcher
    for field in researcher._meta.concrete_fields:
        assert getattr(found.user, field.attname) == getattr(researcher, field.attname)
    assert found.robot_run.pk == finished_run.pk
    assert found.robot_run.table == finished_run.table
    assert found.robot_run.object_slugs == finished_run.object_slugs
    with django_assert_num_queries(0):  # the statement read the roles as well
        assert is_researcher(found.user) and not is_robot(found.user)
    failed = FailedModelRunFactory()
    assert selectors.token_with_robot_run(key=token.key, run=failed.pk).robot_run is None
    assert selectors.token_with_robot_run(key=token.key, run=999999).robot_run is None
    assert not hasattr(selectors.token_with_robot_run(key=token.key, run="1"), "robot_run")
    assert selectors.token_with_robot_run(key="not-a-token", run=finished_run.pk) is None


@pytest.mark.django_db
def test_observe_with_the_run_as_a_numeric_string_reads_it_on_its_own(robot, finished_run):
    response = robot.post(URL, {"run": str(finished_run.pk), "utterance": {}}, format="json")
    assert response.status_code == 200
    assert response.json()["run"] == finished_run.pk


@pytest.mark.django_db
def test_observe_with_an_inactive_users_token_is_401(robot, researcher, finished_run):
    researcher.is_active = False
    researcher.save()
    response = robot.post(URL, {"run": finished_run.pk, "utterance": {}}, format="json")
    assert response.status_code == 401
    assert response.json()["detail"] == "User inactive or deleted."


@pytest.mark.django_db
def test_observe_with_a_body_that_is_not_json_is_400(robot):
    response = robot.post(URL, "{not json", content_type="application/json")
    assert response.status_code == 400
    assert "The body is not valid JSON" in response.json()["detail"]
    anonymous = APIClient().post(URL, "{not json", content_type="application/json")
    assert anonymous.status_code == 401


@pytest.mark.django_db
def test_a_deleted_run_no_longer_answers(robot, finished_run):
    payload = {"run": finished_run.pk, "utterance": {"o1": "T"}}
    assert robot.post(URL, payload, format="json").status_code == 200
    finished_run.delete()
    response = robot.post(URL, payload, format="json")
    assert response.status_code == 404
    assert response.json()["detail"] == f"No finished model run {payload['run']}."


@pytest.mark.django_db
def test_observe_tracks_the_objects_the_run_was_trained_on(robot, finished_run, imported_study):
    """Objects added to or removed from the study later do not change what a run knows."""
    assert finished_run.object_slugs == [f"o{k}" for k in range(1, 9)]
    SceneObject.objects.filter(study=imported_study, slug="o8").delete()
    SceneObjectFactory(study=imported_study, slug="late", order=99)
    body = robot.post(URL, {"run": finished_run.pk, "utterance": {}}, format="json").json()
    assert list(body["beliefs"]) == [f"o{k}" for k in range(1, 9)]
    response = robot.post(URL, {"run": finished_run.pk, "utterance": {"late": "T"}}, format="json")
    assert response.status_code == 400
    assert "utterance: unknown object 'late'" in response.json()["problems"][0]


@pytest.mark.django_db
def test_observe_names_every_bad_belief(robot, finished_run):
    beliefs = {"o1": [0.5, 0.6, 0.0], "o2": [0.2, 0.3, 0.5], "o3": None}
    response = robot.post(
        URL, {"run": finished_run.pk, "beliefs": beliefs, "utterance": {}}, format="json"
    )
    assert response.status_code == 400
    problems = response.json()["problems"]
    assert len(problems) == 2
    assert problems[0].startswith("beliefs['o1']: belief must sum to 1")
    assert problems[1] == "beliefs['o3']: belief must be 3 non-negative numbers, got None"


@pytest.mark.django_db
def test_observe_with_a_session_works_too(client, finished_run, researcher):
    client.force_login(researcher)
    response = client.post(
        URL, {"run": finished_run.pk, "utterance": {"o2": "M"}}, content_type="application/json"
    )
    assert response.status_code == 200


@pytest.mark.django_db
def test_observe_without_credentials_is_401(finished_run):
    response = APIClient().post(URL, {"run": finished_run.pk, "utterance": {}}, format="json")
    assert response.status_code == 401
    assert "credentials were not provided" in response.json()["detail"]


@pytest.mark.django_db
def test_observe_with_a_wrong_token_is_401(finished_run):
    client = APIClient()
    client.credentials(HTTP_AUTHORIZATION="Token not-a-token")
    response = client.post(URL, {"run": finished_run.pk, "utterance": {}}, format="json")
    assert response.status_code == 401
    assert response.json()["detail"] == "Invalid token."


@pytest.mark.django_db
def test_observe_unknown_or_failed_run_is_404(robot):
    response = robot.post(URL, {"run": 999999, "utterance": {}}, format="json")
    assert response.status_code == 404
    assert response.json()["detail"] == "No finished model run 999999."
    failed = FailedModelRunFactory()
    assert robot.post(URL, {"run": failed.pk, "utterance": {}}, format="json").status_code == 404


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("payload", "message"),
    [
        ({"utterance": {"o1": "T"}}, "run: This field is required."),
        ({"run": "x", "utterance": {}}, "run: A valid integer is required."),
        ({"utterance": "T"}, "utterance: Expected a dictionary"),
        ({"utterance": {"ghost": "T"}}, "utterance: unknown object 'ghost'"),
        ({"beliefs": {"ghost": [1, 0, 0]}, "utterance": {}}, "beliefs: unknown object 'ghost'"),
        ({"utterance": {"o1": "X"}}, "linguistic status must be one of ('N', 'M', 'T'), not 'X'"),
        ({"utterance": {"o1": [0.5, 0.4, 0.0]}}, "linguistic status must sum to 1"),
        ({"utterance": {"o1": {"N": 0.5, "Q": 0.5}}}, "unknown linguistic status(es) ['Q']"),
        ({"utterance": {"o1": [1, 0]}}, "linguistic status must be 3 non-negative numbers"),
        (
            {"beliefs": {"o1": [0.5, 0.6, 0.0]}, "utterance": {}},
            "beliefs['o1']: belief must sum to 1",
        ),
        ({"utterance": {}, "prior": "flat"}, 'prior: "flat" is not a valid choice.'),
    ],
)
def test_observe_bad_input_is_400_with_a_message(robot, finished_run, payload, message):
    payload = (
        {"run": finished_run.pk} | payload
        if "run" not in payload and "run: This" not in message
        else payload
    )
    response = robot.post(URL, payload, format="json")
    assert response.status_code == 400
    body = response.json()
    assert any(message in problem for problem in body["problems"]), body


@pytest.mark.django_db
def test_observe_is_in_the_openapi_schema(client, researcher):
    client.force_login(researcher)
    schema = client.get("/api/schema/", HTTP_ACCEPT="application/json").content.decode()
    assert "/api/engine/observe" in schema and "engine_observe" in schema
    assert "First utterance" in schema


# --- Bodies: credentials before the body, and the body within its limits -------------------

DEEP = b"[" * 1000 + b"]" * 1000
LARGE = b'{"run": 1, "utterance": {}, "pad": "' + b"x" * (MAX_BODY_BYTES + 1) + b'"}'


@pytest.fixture
def body_reads(monkeypatch):
    """Count the bodies the bounded JSON parser is asked to read."""
    calls = []
    parse = BoundedJSONParser.parse

    def counted(self, *args, **kwargs):
        calls.append(1)
        return parse(self, *args, **kwargs)

    monkeypatch.setattr(BoundedJSONParser, "parse", counted)
    return calls


def api_names(namespace: str) -> list[str]:
    """Names of the DRF views among namespace's URL patterns."""
    patterns = get_resolver().namespace_dict[namespace][1].url_patterns
    return [p.name for p in patterns if issubclass(getattr(p.callback, "cls", object), APIView)]


def test_observe_is_the_one_api_of_modeling():
    assert api_names("modeling") == ["observe"]


@pytest.mark.django_db
@pytest.mark.parametrize("name", api_names("modeling"))
@pytest.mark.parametrize(
    ("raw", "answer", "reason"),
    [(DEEP, 400, "nested more than 16 levels"), (LARGE, 413, "larger than 262144 bytes")],
    ids=["deep", "large"],
)
def test_every_modeling_api_refuses_a_deep_or_large_body(token_client, name, raw, answer, reason):
    url = reverse(f"modeling:{name}")
    for _ in range(2):  # the key's first call, then a call with a key known to be good
        response = token_client.post(url, raw, content_type="application/json")
        assert response.status_code == answer
        assert reason in response.json()["detail"]


@pytest.mark.django_db
@pytest.mark.parametrize("raw", [DEEP, LARGE], ids=["deep", "large"])
@pytest.mark.parametrize("header", [None, "Token not-a-token", "Token " + "0" * 40, "Bearer x"])
def test_a_bogus_or_missing_token_is_401_without_the_body_being_read(body_reads, raw, header):
    client = APIClient()
    if header:
        client.credentials(HTTP_AUTHORIZATION=header)
    response = client.post(URL, raw, content_type="application/json")
    assert response.status_code == 401
    assert response["WWW-Authenticate"] == "Token"
    assert body_reads == []


@pytest.mark.django_db
def test_a_revoked_key_is_401_and_forgotten(token_client, researcher, body_reads):
    payload = {"run": 999999, "utterance": {}}
    assert token_client.post(URL, payload, format="json").status_code == 404  # authenticated
    Token.objects.filter(user=researcher).delete()
    response = token_client.post(URL, DEEP, content_type="application/json")
    assert response.status_code == 401 and response.json()["detail"] == "Invalid token."
    # The known key's body was read once, before the query found the key gone; never again.
    reads = len(body_reads)
    assert token_client.post(URL, DEEP, content_type="application/json").status_code == 401
    assert len(body_reads) == reads


@pytest.mark.django_db
@pytest.mark.parametrize("run", [10**30, -(10**30), 2**63, 0, True, 1.5, "9" * 40])
def test_observe_with_a_run_id_no_column_holds_is_400(token_client, run):
    for _ in range(2):  # read by the serializer alone, then with the token as well
        response = token_client.post(URL, {"run": run, "utterance": {}}, format="json")
        assert response.status_code == 400, response.content
        assert response.json()["problems"][0].startswith("run: ")


@pytest.mark.django_db
def test_observe_refuses_a_form_body_with_415(token_client):
    response = token_client.post(URL, {"run": "1"})
    assert response.status_code == 415
