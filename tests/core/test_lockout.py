"""Log-in lock-out: a few failures for an account from one address lock that pair out, with a page."""

from datetime import timedelta

import pytest
from axes.models import AccessAttempt
from django.conf import settings
from django.http import HttpRequest
from django.test import Client

from tests.factories import ResearcherFactory

pytestmark = pytest.mark.django_db

PASSWORD = "pw-for-tests"  # tests.factories.UserFactory's
LIMIT = settings.AXES_FAILURE_LIMIT
LOGIN_URLS = ["/accounts/login/", "/admin/login/"]


def attempt(client: Client, url: str, username: str, password: str = "wrong", **extra):
    return client.post(url, {"username": username, "password": password}, **extra)


def signed_in(client: Client) -> bool:
    return "_auth_user_id" in client.session


def assert_lockout_page(response) -> None:
    assert response.status_code == 429
    text = response.content.decode()
    assert "Log-in locked for 15 minutes" in text
    assert f"after {LIMIT} wrong passwords for this account from this address" in text
    assert "Try again after" in text and "UTC" in text
    assert response["Retry-After"] == "900"
    # The project's page, under the site's policy, not axes' plain text.
    assert response["Content-Type"].startswith("text/html")
    assert "frame-ancestors 'none'" in response["Content-Security-Policy"]


def test_the_defaults_are_five_failures_and_fifteen_minutes():
    assert settings.AXES_FAILURE_LIMIT == 5
    assert timedelta(minutes=15) == settings.AXES_COOLOFF_TIME
    assert settings.AXES_LOCKOUT_PARAMETERS == [["username", "ip_address"]]


@pytest.mark.parametrize("url", LOGIN_URLS)
def test_wrong_passwords_lock_the_account_and_then_the_right_one_is_refused(client, url):
    researcher = ResearcherFactory()
    for _ in range(LIMIT - 1):
        response = attempt(client, url, researcher.username)
        assert response.status_code == 200
        assert "correct username and password" in response.content.decode()
    assert_lockout_page(attempt(client, url, researcher.username))
    assert_lockout_page(attempt(client, url, researcher.username, PASSWORD))
    assert not signed_in(client)


def test_wrong_passwords_from_elsewhere_do_not_lock_the_owner_out():
    """Nobody can lock a named person out: the attempts count per account and address."""
    victim = ResearcherFactory()
    attacker = Client(REMOTE_ADDR="203.0.113.9")
    for _ in range(LIMIT):
        attempt(attacker, LOGIN_URLS[0], victim.username)
    # The attacker's attempts renew only their own lock-out.
    assert_lockout_page(attempt(attacker, LOGIN_URLS[0], victim.username))
    assert_lockout_page(attempt(attacker, LOGIN_URLS[0], victim.username, PASSWORD))
    assert not signed_in(attacker)
    owner = Client(REMOTE_ADDR="192.0.2.4")
    assert attempt(owner, LOGIN_URLS[0], victim.username, PASSWORD).status_code == 302
    assert signed_in(owner)


def test_wrong_passwords_from_many_addresses_lock_no_one_out():
    victim = ResearcherFactory()
    for k in range(LIMIT):
        attempt(Client(REMOTE_ADDR=f"198.51.100.{k + 1}"), LOGIN_URLS[0], victim.username)
    elsewhere = Client(REMOTE_ADDR="198.51.100.200")
    assert attempt(elsewhere, LOGIN_URLS[0], victim.username, PASSWORD).status_code == 302
    assert signed_in(elsewhere)


def test_an_address_locked_for_one_account_still_logs_in_the_others():
    """Another person behind the same address (a lab's) is not locked out by someone's guesses."""
    guessed, colleague = ResearcherFactory(), ResearcherFactory()
    shared = "203.0.113.9"
    for _ in range(LIMIT):
        attempt(Client(REMOTE_ADDR=shared), LOGIN_URLS[0], guessed.username)
    assert_lockout_page(attempt(Client(REMOTE_ADDR=shared), LOGIN_URLS[1], guessed.username))
    for url in LOGIN_URLS:
        other = Client(REMOTE_ADDR=shared)
        assert attempt(other, url, colleague.username, PASSWORD).status_code == 302, url
        assert signed_in(other)


def test_after_the_cool_off_the_right_password_logs_in(client):
    researcher = ResearcherFactory()
    for _ in range(LIMIT):
        attempt(client, LOGIN_URLS[0], researcher.username)
    assert attempt(client, LOGIN_URLS[0], researcher.username, PASSWORD).status_code == 429
    AccessAttempt.objects.update(
        attempt_time=AccessAttempt.objects.get().attempt_time - timedelta(minutes=16)
    )
    response = attempt(client, LOGIN_URLS[0], researcher.username, PASSWORD)
    assert response.status_code == 302 and signed_in(client)


def test_behind_a_trusted_proxy_the_forwarded_address_counts(client, settings):
    settings.REST_FRAMEWORK = {**settings.REST_FRAMEWORK, "NUM_PROXIES": 1}
    attempt(client, LOGIN_URLS[0], "someone", HTTP_X_FORWARDED_FOR="203.0.113.50, 198.51.100.7")
    assert AccessAttempt.objects.get().ip_address == "198.51.100.7"


def test_without_a_trusted_proxy_a_forwarded_address_is_ignored(client):
    attempt(client, LOGIN_URLS[0], "someone", HTTP_X_FORWARDED_FOR="203.0.113.50")
    assert AccessAttempt.objects.get().ip_address == "127.0.0.1"


def test_a_forwarded_value_that_is_no_address_counts_as_the_peer(client, settings):
    settings.REST_FRAMEWORK = {**settings.REST_FRAMEWORK, "NUM_PROXIES": 1}
    attempt(client, LOGIN_URLS[0], "someone", HTTP_X_FORWARDED_FOR="not-an-address")
    assert AccessAttempt.objects.get().ip_address == "127.0.0.1"


def test_tests_still_log_in_with_force_login_or_login_given_a_request(client):
    researcher = ResearcherFactory()
    client.force_login(researcher)
    assert client.get("/").status_code == 200
    other = Client()
    # axes' backend checks every log-in against its records, so it needs the request.
    assert other.login(request=HttpRequest(), username=researcher.username, password=PASSWORD)
    assert other.get("/").status_code == 200
