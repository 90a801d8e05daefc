"""Writes of a study's people: its one owner, its collaborators and its read-only analysts."""

from django.contrib.auth import get_user_model
from django.contrib.auth.models import AbstractBaseUser
from django.db import transaction

from core.roles import is_researcher
from studies.models import Study, StudyMembership

OWNER, COLLABORATOR, ANALYST = (
    StudyMembership.OWNER,
    StudyMembership.RESEARCHER,
    StudyMembership.ANALYST,
)
# The roles the people page gives; the owner's place changes hands only by a hand-over.
ADDED_ROLES = (COLLABORATOR, ANALYST)
ROLE_NAMES = dict(StudyMembership.ROLES)


class MembershipRefused(Exception):
    """A change of a study's people that its rules refuse; the message says why."""


def _member(study: Study, user: AbstractBaseUser) -> StudyMembership | None:
    return StudyMembership.objects.select_for_update().filter(study=study, user=user).first()


def _researcher(username: str) -> AbstractBaseUser:
    user = get_user_model().objects.filter(username=username.strip()).first()
    if user is None:
        raise MembershipRefused(f"There is no account named “{username.strip()}”.")
    if not is_researcher(user):
        raise MembershipRefused(
            f"{user.get_username()} is not a researcher: only researchers can join a study."
        )
    return user


def _added_role(role: str) -> str:
    if role not in ADDED_ROLES:
        raise MembershipRefused("Choose a role: collaborator or analyst.")
    return role


@transaction.atomic
def study_owner_give(*, study: Study, owner: AbstractBaseUser | None) -> None:
    """Make owner the owner of study, which has none yet (a new study, an unclaimed one)."""
    if owner is None:
        return
    if StudyMembership.objects.filter(study=study, role=OWNER).exists():
        raise MembershipRefused("This study has an owner already.")
    StudyMembership.objects.update_or_create(study=study, user=owner, defaults={"role": OWNER})


@transaction.atomic
def membership_add(*, study: Study, username: str, role: str) -> StudyMembership:
    """Add the researcher named username to study as a collaborator or an analyst."""
    role = _added_role(role)
    user = _researcher(username)
    if not StudyMembership.objects.filter(study=study, role=OWNER).exists():
        raise MembershipRefused("Nobody owns this study yet: claim it before adding people.")
    existing = _member(study, user)
    if existing is not None:
        raise MembershipRefused(
            f"{user.get_username()} is already a member of this study "
            f"({ROLE_NAMES[existing.role].lower()})."
        )
    return StudyMembership.objects.create(study=study, user=user, role=role)


def _existing(study: Study, username: str) -> StudyMembership:
    membership = (
        StudyMembership.objects.select_for_update()
        .select_related("user")
        .filter(study=study, user__username=username)
        .first()
    )
    if membership is None:
        raise MembershipRefused(f"{username} is not a member of this study.")
    return membership


@transaction.atomic
def membership_role_set(*, study: Study, username: str, role: str) -> StudyMembership:
    """Make the member named username a collaborator or an analyst of study."""
    role = _added_role(role)
    membership = _existing(study, username)
    if membership.role == OWNER:
        raise MembershipRefused(
            "The owner's role cannot be changed: hand ownership to a collaborator first."
        )
    membership.role = role
    membership.save(update_fields=["role"])
    return membership


@transaction.atomic
def membership_remove(*, study: Study, username: str) -> None:
    """Take the member named username off study (its owner stays until they hand it over)."""
    membership = _existing(study, username)
    if membership.role == OWNER:
        raise MembershipRefused(
            "The owner cannot be removed while they own the study: "
            "hand ownership to a collaborator first."
        )
    membership.delete()


@transaction.atomic
def ownership_hand(*, study: Study, username: str) -> StudyMembership:
    """Hand study's ownership to its collaborator username; the old owner becomes a collaborator."""
    membership = _existing(study, username)
    if membership.role == OWNER:
        raise MembershipRefused(f"{username} owns this study already.")
    if membership.role != COLLABORATOR:
        raise MembershipRefused(
            f"Ownership goes to a collaborator only: make {username} a collaborator first."
        )
    # Demoted first: the database holds one owner per study at every moment.
    StudyMembership.objects.filter(study=study, role=OWNER).update(role=COLLABORATOR)
    membership.role = OWNER
    membership.save(update_fields=["role"])
    return membership
