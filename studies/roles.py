"""The two staff roles (Django groups) and the checks views use to enforce them."""

from django.contrib.auth import get_user_model
from django.contrib.auth.decorators import user_passes_test
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser, Group
from django.db import connection
from rest_framework.authtoken.models import Token

RESEARCHER = "researcher"
ANNOTATOR = "annotator"
ROLES = (RESEARCHER, ANNOTATOR)


def user_with_roles(*, pk: int | None = None, token: str | None = None):
    """Return the user with id pk, or owning API token `token`, with their roles; else None.

    One statement, written out because composing the roles' EXISTS subqueries with the ORM cost
    several times more than running them; has_role then needs no query of its own. A user
    found by token carries the token's key as `token_key`.
    """
    User = get_user_model()
    quote = connection.ops.quote_name
    memberships = User.groups.through
    user_column = quote(memberships._meta.get_field("user").column)
    group_column = quote(memberships._meta.get_field("group").column)
    flags = ", ".join(
        f"EXISTS (SELECT 1 FROM {quote(memberships._meta.db_table)} m "
        f"JOIN {quote(Group._meta.db_table)} g ON g.{quote('id')} = m.{group_column} "
        f"WHERE m.{user_column} = u.{quote('id')} AND g.{quote('name')} = %s) AS {_flag(role)}"
        for role in ROLES
    )
    users = quote(User._meta.db_table)
    if token is not None:
        tokens = quote(Token._meta.db_table)
        sql = (
            f"SELECT u.*, t.{quote('key')} AS token_key, {flags} FROM {tokens} t "
            f"JOIN {users} u ON u.{quote('id')} = t.{quote('user_id')} WHERE t.{quote('key')} = %s"
        )
        params = [*ROLES, token]
    else:
        sql = f"SELECT u.*, {flags} FROM {users} u WHERE u.{quote('id')} = %s"
        params = [*ROLES, pk]
    return next(iter(User.objects.raw(sql, params)), None)


def has_role(user: AbstractBaseUser | AnonymousUser, role: str) -> bool:
    """Return whether user belongs to the group named role (superusers have every role)."""
    if not user.is_authenticated or not user.is_active:
        return False
    if user.is_superuser:
        return True
    known = getattr(user, _flag(role), None)
    if known is not None:
        return bool(known)  # SQLite answers EXISTS with 0 or 1
    return user.groups.filter(name=role).exists()


def _flag(role: str) -> str:
    return f"givenness_has_role_{role}"


def is_researcher(user: AbstractBaseUser | AnonymousUser) -> bool:
    """Return whether user may see reports, exports and every annotator's work."""
    return has_role(user, RESEARCHER)


def is_annotator(user: AbstractBaseUser | AnonymousUser) -> bool:
    """Return whether user may annotate the monologues assigned to them."""
    return has_role(user, ANNOTATOR)


def researcher_required(view):
    """Let researchers through; send everyone else to the login page."""
    return user_passes_test(is_researcher)(view)


def annotator_required(view):
    """Let annotators through; send everyone else to the login page."""
    return user_passes_test(is_annotator)(view)


# Apps whose every permission the researcher group holds, so researchers can run studies in the
# admin (material, settings, API tokens) without being superusers.
RESEARCHER_APPS = ("studies", "annotator", "survey", "modeling", "authtoken")


def researcher_permissions_sync(**kwargs) -> None:
    """Give the researcher group every permission of the project's apps (after migrate)."""
    from django.contrib.auth.models import Permission

    group, _ = Group.objects.get_or_create(name=RESEARCHER)
    Group.objects.get_or_create(name=ANNOTATOR)
    group.permissions.add(*Permission.objects.filter(content_type__app_label__in=RESEARCHER_APPS))
