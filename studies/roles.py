"""The two staff roles (Django groups) and the checks views use to enforce them."""

from django.contrib.auth.decorators import user_passes_test
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser

RESEARCHER = "researcher"
ANNOTATOR = "annotator"
ROLES = (RESEARCHER, ANNOTATOR)


def has_role(user: AbstractBaseUser | AnonymousUser, role: str) -> bool:
    """Return whether user belongs to the group named role (superusers have every role)."""
    if not user.is_authenticated or not user.is_active:
        return False
    if user.is_superuser:
        return True
    return user.groups.filter(name=role).exists()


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
    from django.contrib.auth.models import Group, Permission

    group, _ = Group.objects.get_or_create(name=RESEARCHER)
    Group.objects.get_or_create(name=ANNOTATOR)
    group.permissions.add(*Permission.objects.filter(content_type__app_label__in=RESEARCHER_APPS))
