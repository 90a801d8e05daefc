"""A request's user is loaded with their roles, by the session backend and by token auth."""

import pytest
from django.contrib.auth.models import Group
from rest_framework.authtoken.models import Token
from rest_framework.exceptions import AuthenticationFailed

from studies.authentication import RoleModelBackend, RoleTokenAuthentication
from studies.roles import ANNOTATOR, RESEARCHER, has_role, is_annotator, is_researcher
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
def test_a_session_user_comes_with_their_roles(
    factory, researcher, annotator, django_assert_num_queries
):
    user = factory()
    with django_assert_num_queries(1):
        loaded = RoleModelBackend().get_user(user.pk)
        assert loaded == user
        assert is_researcher(loaded) is researcher
        assert is_annotator(loaded) is annotator


@pytest.mark.django_db
def test_a_user_with_both_roles_has_both_and_a_superuser_every_one():
    user = ResearcherFactory()
    user.groups.add(Group.objects.get(name=ANNOTATOR))
    loaded = RoleModelBackend().get_user(user.pk)
    assert has_role(loaded, RESEARCHER) and has_role(loaded, ANNOTATOR)
    boss = UserFactory(is_superuser=True)
    assert has_role(RoleModelBackend().get_user(boss.pk), ANNOTATOR)


@pytest.mark.django_db
def test_the_session_backend_refuses_inactive_and_unknown_users():
    assert RoleModelBackend().get_user(UserFactory(is_active=False).pk) is None
    assert RoleModelBackend().get_user(987654) is None


@pytest.mark.django_db
def test_a_users_roles_are_read_afresh_on_every_load():
    user = AnnotatorFactory()
    assert is_annotator(RoleModelBackend().get_user(user.pk))
    user.groups.clear()
    assert not is_annotator(RoleModelBackend().get_user(user.pk))


@pytest.mark.django_db
def test_a_token_user_comes_with_their_roles(django_assert_num_queries):
    user = AnnotatorFactory()
    token = Token.objects.create(user=user)
    with django_assert_num_queries(1):
        loaded, auth = RoleTokenAuthentication().authenticate_credentials(token.key)
        assert loaded == user and auth == token
        assert is_annotator(loaded) and not is_researcher(loaded)


@pytest.mark.django_db
def test_token_auth_keeps_drfs_refusals():
    with pytest.raises(AuthenticationFailed, match=r"Invalid token\."):
        RoleTokenAuthentication().authenticate_credentials("not-a-token")
    token = Token.objects.create(user=UserFactory(is_active=False))
    with pytest.raises(AuthenticationFailed, match=r"User inactive or deleted\."):
        RoleTokenAuthentication().authenticate_credentials(token.key)


@pytest.mark.django_db
def test_a_user_loaded_without_the_flags_still_asks_the_database(django_assert_num_queries):
    user = AnnotatorFactory()
    plain = type(user).objects.get(pk=user.pk)
    with django_assert_num_queries(1):
        assert is_annotator(plain) is True
