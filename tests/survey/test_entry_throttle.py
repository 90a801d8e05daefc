"""Participant entry per address: generous enough for a lab, a script's flood gets a kind page."""

import pytest
from django.conf import settings
from django.test import Client

from survey.models import Participant
from survey.throttles import EntryThrottle
from tests.survey.factories import Walker

pytestmark = pytest.mark.django_db


def test_an_address_may_start_three_hundred_participants_an_hour():
    assert settings.REST_FRAMEWORK["DEFAULT_THROTTLE_RATES"]["participant_entry"] == "300/hour"
    assert EntryThrottle().parse_rate(EntryThrottle().get_rate()) == (300, 3600)


def test_a_flood_of_entries_from_one_address_gets_a_page_saying_when_to_come_back(
    demo_study, throttle_clock, monkeypatch
):
    monkeypatch.setattr(EntryThrottle, "rate", "5/hour", raising=False)

    def lab() -> Client:
        """A browser of its own on one of the lab's computers, all behind one address."""
        return Client(REMOTE_ADDR="192.0.2.10")

    for _ in range(5):
        assert Walker(demo_study, lab()).consent().status_code == 302
    assert Participant.objects.count() == 5
    throttle_clock[0] += 600
    refused = Walker(demo_study, lab()).entry_page()
    assert refused.status_code == 429
    text = refused.content.decode()
    assert "This study has been started very many times from your network" in text
    assert "Please try again in 50 minutes." in text
    assert refused["Retry-After"] == "3000"
    # The page is a participant page: MTurk may show it in its frame.
    assert "X-Frame-Options" not in refused
    assert "frame-ancestors https://worker.mturk.com" in refused["Content-Security-Policy"]
    # Another address enters as usual, and this one again once the hour has passed.
    assert Walker(demo_study, Client(REMOTE_ADDR="192.0.2.11")).consent().status_code == 302
    throttle_clock[0] += 3000
    assert Walker(demo_study, lab()).consent().status_code == 302
    assert Participant.objects.count() == 7


def test_a_participant_in_the_middle_of_the_study_is_not_counted(
    demo_study, throttle_clock, monkeypatch
):
    monkeypatch.setattr(EntryThrottle, "rate", "1/hour", raising=False)
    walker = Walker(demo_study, Client(REMOTE_ADDR="192.0.2.20"))
    assert walker.consent().status_code == 302
    # The steps after the entry page are never throttled.
    assert walker.memorise().status_code == 302
    assert walker.listen().status_code == 302
