"""API tokens: a researcher's own and the robot accounts', whose keys are shown once only."""

from dataclasses import dataclass
from datetime import datetime

from django.contrib.auth import get_user_model
from django.contrib.auth.models import AbstractBaseUser, Group
from django.core.exceptions import ValidationError
from django.db import transaction
from rest_framework.authtoken.models import Token

from core.roles import ROBOT

# Enough of a key to tell two apart in a list, far too little to use one.
KEY_PREFIX_LENGTH = 6


def key_prefix(key: str) -> str:
    """Return the first characters of a token key, marked as cut off."""
    return f"{key[:KEY_PREFIX_LENGTH]}…"


@dataclass(frozen=True)
class TokenHolder:
    """An account whose token a researcher manages, with its token's prefix (never its key)."""

    user: AbstractBaseUser
    is_robot: bool
    prefix: str | None
    created: datetime | None


def robot_accounts():
    """Return the robot accounts, by name (superusers never count as one)."""
    return (
        get_user_model()
        .objects.filter(groups__name=ROBOT, is_superuser=False)
        .select_related("auth_token")
        .order_by("username")
    )


def token_holders_for(*, researcher: AbstractBaseUser) -> list[TokenHolder]:
    """Return the researcher's own account, then every robot account, with their tokens."""
    own = get_user_model().objects.select_related("auth_token").get(pk=researcher.pk)
    return [_holder(own, is_robot=False)] + [
        _holder(robot, is_robot=True) for robot in robot_accounts() if robot.pk != own.pk
    ]


def _holder(user: AbstractBaseUser, *, is_robot: bool) -> TokenHolder:
    token = getattr(user, "auth_token", None)
    return TokenHolder(
        user=user,
        is_robot=is_robot,
        prefix=key_prefix(token.key) if token else None,
        created=token.created if token else None,
    )


def others_tokens_for(*, researcher: AbstractBaseUser) -> list[TokenHolder]:
    """Return the tokens of people other than researcher, for a superuser to revoke; else none.

    Keys a person was given before researchers lost the right to mint them can be revoked
    this way; nobody makes a new key for another person.
    """
    if not researcher.is_superuser:
        return []
    robots = robot_accounts().values("pk")
    people = (
        get_user_model()
        .objects.filter(auth_token__isnull=False)
        .exclude(pk=researcher.pk)
        .exclude(pk__in=robots)
        .select_related("auth_token")
        .order_by("username")
    )
    return [_holder(person, is_robot=False) for person in people]


def manageable_user(*, researcher: AbstractBaseUser, user_id: int) -> AbstractBaseUser | None:
    """Return account user_id if researcher may manage its token (their own or a robot's)."""
    if user_id == researcher.pk:
        return get_user_model().objects.get(pk=researcher.pk)
    return robot_accounts().filter(pk=user_id).first()


def revocable_user(*, researcher: AbstractBaseUser, user_id: int) -> AbstractBaseUser | None:
    """Return account user_id if researcher may revoke its token (any account, for a superuser)."""
    user = manageable_user(researcher=researcher, user_id=user_id)
    if user is None and researcher.is_superuser:
        user = get_user_model().objects.filter(pk=user_id).first()
    return user


@transaction.atomic
def robot_create(*, name: str) -> tuple[AbstractBaseUser, str]:
    """Create robot account name (no password, robot role) and its token; return both, key once."""
    User = get_user_model()
    if User.objects.filter(username__iexact=name).exists():
        raise ValidationError(f"An account named {name!r} exists already.")
    robot = User(username=name, is_active=True)
    robot.set_unusable_password()  # a robot never logs in: it only sends its token
    robot.save()
    robot.groups.add(Group.objects.get(name=ROBOT))
    return robot, Token.objects.create(user=robot).key


@transaction.atomic
def token_rotate(*, user: AbstractBaseUser) -> str:
    """Replace user's token (or give them one) and return the new key, the one time it is seen."""
    Token.objects.filter(user=user).delete()
    return Token.objects.create(user=user).key


@transaction.atomic
def token_revoke(*, user: AbstractBaseUser) -> bool:
    """Delete user's token; return whether there was one."""
    deleted, _ = Token.objects.filter(user=user).delete()
    return deleted > 0
