"""An annotator's page is never throttled: a burst of quick edits all goes through."""

import re

import pytest
from rest_framework.test import APIClient

pytestmark = pytest.mark.django_db

CREATE = "/api/annotator/mentions/"


def test_twenty_changes_within_one_second_all_go_through(small_study, annotator, throttle_clock):
    client = APIClient()
    client.force_login(annotator)
    u1 = small_study["u1"]
    state = f"/api/annotator/monologues/{small_study['monologue'].pk}/mentions/"
    assert client.get(state).status_code == 200  # the page loads its state
    words = [(m.start(), m.end()) for m in re.finditer(r"\w+", u1.text)]
    statuses = []
    for start, end in words[:9]:
        body = {"utterance": u1.pk, "start": start, "end": end, "text": u1.text[start:end]}
        statuses.append(
            client.post(
                CREATE, {**body, "objects": [small_study["tube"].pk]}, format="json"
            ).status_code
        )
    statuses += [client.get(state).status_code for _ in range(10)]
    assert statuses == [201] * 9 + [200] * 10
    # The twenty-first request of the same second is the first one refused.
    assert client.get(state).status_code == 429
