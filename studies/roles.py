"""The roles (Django groups) and the checks views and endpoints use to enforce them."""

from functools import wraps

from django.contrib.auth import get_user_model
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser, Group
from django.contrib.auth.views import redirect_to_login
from django.db import connection
from django.template.response import TemplateResponse
from rest_framework.authtoken.models import Token
from rest_framework.permissions import BasePermission

RESEARCHER = "researcher"
ANNOTATOR = "annotator"
# A machine client (a robot that talks): no password, a token a researcher made, and the right
# to call the engine's observe endpoint only.
ROBOT = "robot"
ROLES = (RESEARCHER, ANNOTATOR, ROBOT)
# How the refusal page names what a page needs.
ROLE_NAMES = {RESEARCHER: "a researcher", ANNOTATOR: "an annotator", ROBOT: "a robot account"}


def user_with_roles(*, pk: int | None = None, token: str | None = None):
    """Return the user with id pk, or owning API token `token`, with their roles; else None.

    One statement, written out because composing the roles' EXISTS subqueries with the ORM cost
    several times more than running them; has_role then needs no query of its own. A user
    found by token carries the token's key as `token_key`.
    """
    User = get_user_model()
    quote = connection.ops.quote_name
    flags, params = role_flags_sql("u")
    users = quote(User._meta.db_table)
    if token is not None:
        tokens = quote(Token._meta.db_table)
        sql = (
            f"SELECT u.*, t.{quote('key')} AS token_key, {flags} FROM {tokens} t "
            f"JOIN {users} u ON u.{quote('id')} = t.{quote('user_id')} WHERE t.{quote('key')} = %s"
        )
        params = [*params, token]
    else:
        sql = f"SELECT u.*, {flags} FROM {users} u WHERE u.{quote('id')} = %s"
        params = [*params, pk]
    return next(iter(User.objects.raw(sql, params)), None)


def role_flags_sql(user_alias: str) -> tuple[str, list[str]]:
    """Return the select-list columns flagging each role of user row `user_alias`, and params.

    Any raw query that loads users can add them, so that has_role needs no query of its own.
    """
    User = get_user_model()
    quote = connection.ops.quote_name
    memberships = User.groups.through
    user_column = quote(memberships._meta.get_field("user").column)
    group_column = quote(memberships._meta.get_field("group").column)
    flags = ", ".join(
        f"EXISTS (SELECT 1 FROM {quote(memberships._meta.db_table)} m "
        f"JOIN {quote(Group._meta.db_table)} g ON g.{quote('id')} = m.{group_column} "
        f"WHERE m.{user_column} = {user_alias}.{quote('id')} AND g.{quote('name')} = %s) "
        f"AS {_flag(role)}"
        for role in ROLES
    )
    return flags, list(ROLES)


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


def is_robot(user: AbstractBaseUser | AnonymousUser) -> bool:
    """Return whether user is a robot account, which may only call the engine."""
    return has_role(user, ROBOT)


def role_required(role: str):
    """Let users with role through, send anonymous users to log in, refuse the rest with 403.

    A signed-in user is never sent to the login page, which would send them straight back.
    """

    def decorator(view):
        @wraps(view)
        def checked(request, *args, **kwargs):
            if has_role(request.user, role):
                return view(request, *args, **kwargs)
            if not request.user.is_authenticated:
                return redirect_to_login(request.get_full_path())
            return role_refusal(request, role)

        return checked

    return decorator


def role_refusal(request, role: str) -> TemplateResponse:
    """Answer 403 with a page naming who is signed in and which role the page needs."""
    held = [ROLE_NAMES[name] for name in ROLES if has_role(request.user, name)]
    return TemplateResponse(
        request, "403.html", {"needed_role": ROLE_NAMES[role], "held_roles": held}, status=403
    )


researcher_required = role_required(RESEARCHER)
annotator_required = role_required(ANNOTATOR)


class IsResearcherOrRobot(BasePermission):
    """Let researchers and robot accounts call an endpoint (the engine's observe step)."""

    message = "Only researchers and robot accounts may call the engine."

    def has_permission(self, request, view) -> bool:
        return is_researcher(request.user) or is_robot(request.user)


# Apps whose every permission the researcher group holds, so researchers can run studies in the
# admin (material, settings, the list of API tokens, which shows no key) without being
# superusers.
RESEARCHER_APPS = ("studies", "annotator", "survey", "modeling", "authtoken")


def researcher_permissions_sync(**kwargs) -> None:
    """Give the researcher group every permission of the project's apps (after migrate)."""
    from django.contrib.auth.models import Permission

    group, _ = Group.objects.get_or_create(name=RESEARCHER)
    Group.objects.get_or_create(name=ANNOTATOR)
    Group.objects.get_or_create(name=ROBOT)
    group.permissions.add(*Permission.objects.filter(content_type__app_label__in=RESEARCHER_APPS))
