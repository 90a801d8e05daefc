"""The API throttles: one robot's flood is answered 429, fifty robots at their pace never are."""

import pytest
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient

from tests.factories import ResearcherFactory

pytestmark = pytest.mark.django_db

URL = "/api/engine/observe"


def robot_client() -> APIClient:
    client = APIClient()
    token = Token.objects.create(user=ResearcherFactory())
    client.credentials(HTTP_AUTHORIZATION=f"Token {token.key}")
    return client


def observe(client: APIClient, run) -> int:
    return client.post(URL, {"run": run.pk, "utterance": {"o1": "T"}}, format="json")


def test_one_robots_flood_is_throttled_while_the_others_go_on(finished_run, throttle_clock):
    flooding, other = robot_client(), robot_client()
    for _ in range(20):
        assert observe(flooding, finished_run).status_code == 200
    refused = observe(flooding, finished_run)
    assert refused.status_code == 429
    assert refused.json()["detail"] == "Request was throttled. Expected available in 1 second."
    assert refused["Retry-After"] == "1"
    assert observe(other, finished_run).status_code == 200
    throttle_clock[0] += 1.0
    assert observe(flooding, finished_run).status_code == 200


def test_fifty_robots_calling_a_few_times_a_second_are_never_throttled(
    finished_run, throttle_clock
):
    robots = [robot_client() for _ in range(50)]
    # Five calls each within one and the same second, all from one address (a lab's robots).
    statuses = {observe(robot, finished_run).status_code for _ in range(5) for robot in robots}
    assert statuses == {200}


def test_a_signed_out_client_is_throttled_by_address(db, throttle_clock, settings):
    settings.API_DOCS_PUBLIC = True  # the schema is then an API a signed-out client may call
    for _ in range(5):
        assert APIClient().get("/api/schema/").status_code == 200
    assert APIClient().get("/api/schema/").status_code == 429
    assert APIClient(REMOTE_ADDR="198.51.100.3").get("/api/schema/").status_code == 200
