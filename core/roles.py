"""The roles (Django groups) and the checks views and endpoints use to enforce them."""

from functools import wraps

from django.contrib.auth import get_user_model
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser, Group
from django.contrib.auth.views import redirect_to_login
from django.db import connection
from django.template.response import TemplateResponse
from rest_framework.permissions import BasePermission

RESEARCHER = "researcher"
ANNOTATOR = "annotator"
# A machine client (a robot that talks): no password, a token a researcher made, and the right
# to call the engine's observe endpoint only.
ROBOT = "robot"
ROLES = (RESEARCHER, ANNOTATOR, ROBOT)
# How the refusal page names what a page needs.
ROLE_NAMES = {RESEARCHER: "a researcher", ANNOTATOR: "an annotator", ROBOT: "a robot account"}


def role_flags_sql(user_alias: str) -> tuple[str, list[str]]:
    """Return select-list columns flagging each role of user row `user_alias`, and their params.

    For the one written-out statement that loads a user (the robot's observe call, see
    modeling.selectors); roles_from_flags then fills the user's role cache from the row.
    """
    User = get_user_model()
    quote = connection.ops.quote_name
    memberships = User.groups.through._meta
    groups = Group._meta
    user_column = quote(memberships.get_field("user").column)
    group_column = quote(memberships.get_field("group").column)
    flags = ", ".join(
        f"EXISTS (SELECT 1 FROM {quote(memberships.db_table)} m "
        f"JOIN {quote(groups.db_table)} g ON g.{quote(groups.pk.column)} = m.{group_column} "
        f"WHERE m.{user_column} = {user_alias}.{quote(User._meta.pk.column)} "
        f"AND g.{quote(groups.get_field('name').column)} = %s) AS {_flag(role)}"
        for role in ROLES
    )
    return flags, list(ROLES)


def roles_from_flags(user: AbstractBaseUser) -> None:
    """Fill user's role cache from the flag columns role_flags_sql added to its row."""
    # SQLite answers EXISTS with 0 or 1.
    setattr(user, ROLE_CACHE, frozenset(role for role in ROLES if getattr(user, _flag(role))))


def _flag(role: str) -> str:
    return f"givenness_has_role_{role}"


# Where a user object keeps its roles once read, as contrib.auth keeps permissions in
# _perm_cache: the request's user is loaded once per request, so one query serves every check.
ROLE_CACHE = "_givenness_role_cache"


def user_roles(user: AbstractBaseUser) -> frozenset[str]:
    """Return the project's roles user holds, read once per user object."""
    roles = getattr(user, ROLE_CACHE, None)
    if roles is None:
        roles = frozenset(user.groups.filter(name__in=ROLES).values_list("name", flat=True))
        setattr(user, ROLE_CACHE, roles)
    return roles


def has_role(user: AbstractBaseUser | AnonymousUser, role: str) -> bool:
    """Return whether user belongs to the group named role (superusers have every role)."""
    if not user.is_authenticated or not user.is_active:
        return False
    return user.is_superuser or role in user_roles(user)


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
