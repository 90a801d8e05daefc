"""A request's user has their roles read once, whether signed in by session or by token."""

import pytest
from django.contrib.auth.backends import ModelBackend
from django.contrib.auth.models import Group
from rest_framework.authtoken.models import Token
from rest_framework.exceptions import AuthenticationFailed

from core.authentication import RoleTokenAuthentication
from core.roles import ANNOTATOR, RESEARCHER, has_role, is_annotator, is_researcher, is_robot
from tests.factories import AnnotatorFactory, ResearcherFactory, UserFactory


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("factory", "researcher", "annotator"),
    [
        (ResearcherFactory, True, False),
        (AnnotatorFactory, False, True),
        (UserFactory, False, False),
    ],
)
def test_a_session_users_roles_are_read_once_for_every_check(
    factory, researcher, annotator, django_assert_num_queries
):
    user = factory()
    loaded = ModelBackend().get_user(user.pk)
    assert loaded == user
    # The count is the behaviour: a request checks roles many times, the database is asked once.
    with django_assert_num_queries(1):
        assert is_researcher(loaded) is researcher
        assert is_annotator(loaded) is annotator
        assert is_robot(loaded) is False
        assert is_researcher(loaded) is researcher


@pytest.mark.django_db
def test_a_user_with_both_roles_has_both_and_a_superuser_every_one():
    user = ResearcherFactory()
    user.groups.add(Group.objects.get(name=ANNOTATOR))
    loaded = ModelBackend().get_user(user.pk)
    assert has_role(loaded, RESEARCHER) and has_role(loaded, ANNOTATOR)
    boss = UserFactory(is_superuser=True)
    assert has_role(ModelBackend().get_user(boss.pk), ANNOTATOR)


@pytest.mark.django_db
def test_the_session_backend_refuses_inactive_and_unknown_users():
    assert ModelBackend().get_user(UserFactory(is_active=False).pk) is None
    assert ModelBackend().get_user(987654) is None


@pytest.mark.django_db
def test_a_users_roles_are_read_afresh_on_every_load():
    user = AnnotatorFactory()
    assert is_annotator(ModelBackend().get_user(user.pk))
    user.groups.clear()
    assert not is_annotator(ModelBackend().get_user(user.pk))


@pytest.mark.django_db
def test_a_token_user_has_their_roles():
    user = AnnotatorFactory()
    token = Token.objects.create(user=user)
    loaded, auth = RoleTokenAuthentication().authenticate_credentials(token.key)
    assert loaded == user and auth == token
    assert is_annotator(loaded) and not is_researcher(loaded) and not is_robot(loaded)


@pytest.mark.django_db
def test_token_auth_keeps_drfs_refusals():
    with pytest.raises(AuthenticationFailed, match=r"Invalid token\."):
        RoleTokenAuthentication().authenticate_credentials("not-a-token")
    token = Token.objects.create(user=UserFactory(is_active=False))
    with pytest.raises(AuthenticationFailed, match=r"User inactive or deleted\."):
        RoleTokenAuthentication().authenticate_credentials(token.key)
