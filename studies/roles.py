"""The two staff roles (Django groups) and the checks views use to enforce them."""

from django.contrib.auth.decorators import user_passes_test
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser, Group
from django.db.models import Exists, OuterRef, QuerySet

RESEARCHER = "researcher"
ANNOTATOR = "annotator"
ROLES = (RESEARCHER, ANNOTATOR)


def role_flags(user_column: str = "pk") -> dict[str, Exists]:
    """Return annotations saying whether the user in user_column holds each role.

    A user loaded with them (see with_roles) answers has_role without a query of its own.
    """
    return {
        _flag(role): Exists(Group.objects.filter(user=OuterRef(user_column), name=role))
        for role in ROLES
    }


def with_roles(users: QuerySet) -> QuerySet:
    """Return users annotated with the roles they hold, read in the same query."""
    return users.annotate(**role_flags())


def copy_roles(source: object, user: AbstractBaseUser) -> None:
    """Give user the role flags read into source (a row annotated with role_flags)."""
    for role in ROLES:
        setattr(user, _flag(role), getattr(source, _flag(role)))


def has_role(user: AbstractBaseUser | AnonymousUser, role: str) -> bool:
    """Return whether user belongs to the group named role (superusers have every role)."""
    if not user.is_authenticated or not user.is_active:
        return False
    if user.is_superuser:
        return True
    known = getattr(user, _flag(role), None)
    if known is not None:
        return known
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
