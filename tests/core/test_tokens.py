"""API tokens: researchers manage their own and the robots' keys, see each key once, nobody else's."""

import pytest
from django.contrib.auth.models import User
from django.urls import reverse
from rest_framework.authtoken.models import Token

from core.roles import ROBOT
from core.tokens import robot_create
from tests.factories import AnnotatorFactory, ResearcherFactory, UserFactory

pytestmark = pytest.mark.django_db


@pytest.fixture
def people():
    """Return a researcher signed in below, and three other people who each hold a token."""
    others = {
        "annotator": AnnotatorFactory(),
        "colleague": ResearcherFactory(),
        "boss": UserFactory(is_superuser=True, is_staff=True),
    }
    keys = {name: Token.objects.create(user=user).key for name, user in others.items()}
    return others, keys


@pytest.fixture
def signed_in(client, researcher):
    client.force_login(researcher)
    return client


def test_the_page_lists_own_and_robot_keys_by_prefix_and_nobody_elses(
    signed_in, researcher, people
):
    others, keys = people
    own = Token.objects.create(user=researcher).key
    _, robot_key = robot_create(name="tube-robot")
    page = signed_in.get(reverse("tokens")).content.decode()
    assert f"<code>{own[:6]}…</code>" in page and f"<code>{robot_key[:6]}…</code>" in page
    assert own not in page and robot_key not in page
    for name, user in others.items():
        assert keys[name][:6] not in page, name
        assert f'data-account="{user.username}"' not in page, name


def test_a_new_robot_gets_a_key_shown_in_that_one_answer_only(signed_in):
    response = signed_in.post(reverse("robot-new"), {"name": "tube-robot"})
    assert response.status_code == 200
    robot = User.objects.get(username="tube-robot")
    key = Token.objects.get(user=robot).key
    page = response.content.decode()
    assert f'<code class="key" data-key-for="tube-robot">{key}</code>' in page
    assert "Copy it now: it is not shown again" in page
    assert "no-store" in response["Cache-Control"]
    assert key not in str(dict(signed_in.session)) and key not in str(signed_in.cookies)
    assert key not in signed_in.get(reverse("tokens")).content.decode()
    assert list(robot.groups.values_list("name", flat=True)) == [ROBOT]
    assert not robot.has_usable_password()


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("researcher-taken", "An account named &#x27;researcher-taken&#x27; exists already."),
        ("no spaces", "Enter a valid username."),
        ("", "This field is required."),
    ],
)
def test_a_robot_name_that_cannot_be_an_account_is_refused(signed_in, name, message):
    UserFactory(username="researcher-taken")
    before = User.objects.count()
    response = signed_in.post(reverse("robot-new"), {"name": name})
    assert response.status_code == 400
    assert message in response.content.decode()
    assert User.objects.count() == before and not Token.objects.exists()


def test_a_new_key_replaces_the_old_one(signed_in, researcher):
    old = Token.objects.create(user=researcher).key
    response = signed_in.post(reverse("token-new", args=[researcher.pk]))
    new = Token.objects.get(user=researcher).key
    assert new != old
    assert f">{new}</code>" in response.content.decode()
    assert old not in response.content.decode()
    assert not Token.objects.filter(key=old).exists()


def test_revoking_deletes_a_robots_key_and_says_so(signed_in):
    robot, _ = robot_create(name="tube-robot")
    response = signed_in.post(reverse("token-revoke", args=[robot.pk]), follow=True)
    assert not Token.objects.filter(user=robot).exists()
    assert "The key of tube-robot was revoked." in response.content.decode()


@pytest.mark.parametrize("whose", ["annotator", "colleague", "boss"])
@pytest.mark.parametrize("action", ["token-new", "token-revoke"])
def test_another_persons_key_can_be_neither_made_nor_revoked(signed_in, people, whose, action):
    others, keys = people
    response = signed_in.post(reverse(action, args=[others[whose].pk]))
    assert response.status_code == 404
    assert Token.objects.get(user=others[whose]).key == keys[whose]
    assert keys[whose] not in response.content.decode()


def test_the_token_admin_lists_a_researchers_own_and_the_robots_tokens_without_keys(
    signed_in, researcher, people
):
    others, keys = people
    own = Token.objects.create(user=researcher).key
    _, robot_key = robot_create(name="tube-robot")
    page = signed_in.get(reverse("admin:authtoken_tokenproxy_changelist")).content.decode()
    assert f"{own[:6]}…" in page and f"{robot_key[:6]}…" in page
    assert own not in page and robot_key not in page
    for name in others:
        assert keys[name][:6] not in page, name


def test_the_superusers_token_admin_lists_every_token_without_its_key(client, people):
    others, keys = people
    client.force_login(others["boss"])
    page = client.get(reverse("admin:authtoken_tokenproxy_changelist")).content.decode()
    for key in keys.values():
        assert f"{key[:6]}…" in page and key not in page


@pytest.mark.parametrize("who", ["researcher", "boss"])
@pytest.mark.parametrize("page", ["change", "history", "delete"])
def test_no_admin_page_shows_a_single_token(client, researcher, people, who, page):
    others, keys = people
    client.force_login(others["boss"] if who == "boss" else researcher)
    robot, robot_key = robot_create(name="tube-robot")
    for user, key in ((robot, robot_key), (others["annotator"], keys["annotator"])):
        response = client.get(reverse(f"admin:authtoken_tokenproxy_{page}", args=[user.pk]))
        assert response.status_code in (302, 403)  # 302: not among the researcher's tokens
        assert key not in response.content.decode()
    adding = client.post(
        reverse("admin:authtoken_tokenproxy_add"), {"user": others["annotator"].pk}
    )
    assert adding.status_code == 403
    assert Token.objects.get(user=others["annotator"]).key == keys["annotator"]


def test_a_superuser_revokes_a_key_a_person_still_holds_but_makes_none(client, people):
    others, keys = people
    client.force_login(others["boss"])
    page = client.get(reverse("tokens")).content.decode()
    assert "Other people's keys" in page
    for name in ("annotator", "colleague"):
        assert f"<code>{keys[name][:6]}…</code>" in page and keys[name] not in page
    annotator = others["annotator"]
    assert client.post(reverse("token-new", args=[annotator.pk])).status_code == 404
    assert Token.objects.get(user=annotator).key == keys["annotator"]
    response = client.post(reverse("token-revoke", args=[annotator.pk]), follow=True)
    assert f"The key of {annotator.username} was revoked." in response.content.decode()
    assert not Token.objects.filter(user=annotator).exists()


def test_a_researcher_sees_no_other_peoples_keys_section(signed_in, people):
    assert "Other people" not in signed_in.get(reverse("tokens")).content.decode()
