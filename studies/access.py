"""Which studies a researcher may see and change: the one place the study-membership rule lives.

A superuser sees and changes every study. A researcher sees the studies they are a member of:
the owner and collaborators change them, an analyst only reads (reports, exports, dashboards)
and may start model runs, which are analysis. A study nobody is a member of yet (one made
before studies had members) stays open to every researcher until someone claims it. A study a
user may not see answers 404, so that its existence is not revealed.
"""

from dataclasses import dataclass
from functools import wraps

from django.contrib.auth.models import AbstractBaseUser, AnonymousUser
from django.core.exceptions import PermissionDenied
from django.db.models import Exists, OuterRef, QuerySet, Subquery
from django.http import Http404
from django.template.response import TemplateResponse

from core.roles import is_researcher, researcher_required
from studies.models import ImportJob, Study, StudyMembership

SAFE_METHODS = ("GET", "HEAD", "OPTIONS")


@dataclass(frozen=True)
class StudyAccess:
    """What a user may do with one study: read it, change it, change its people."""

    study_id: int
    role: str | None  # the user's membership role; None for a non-member (superuser, unclaimed)
    may_write: bool
    may_manage_people: bool


class StudyReadOnly(PermissionDenied):
    """The user may read the study but not change it (an analyst)."""


def studies_for(user: AbstractBaseUser | AnonymousUser, *, write: bool = False) -> QuerySet[Study]:
    """Return the studies user may see (with write: change): their own and the unclaimed ones."""
    if not is_researcher(user):
        return Study.objects.none()
    if user.is_superuser:
        return Study.objects.all()
    members = StudyMembership.objects.filter(study=OuterRef("pk"))
    mine = members.filter(user=user)
    if write:
        mine = mine.filter(role__in=StudyMembership.WRITERS)
    return Study.objects.filter(Exists(mine) | ~Exists(members))


def import_jobs_for(user: AbstractBaseUser | AnonymousUser) -> QuerySet[ImportJob]:
    """Return the imports user may follow: the ones they started (a superuser's: all)."""
    if not is_researcher(user):
        return ImportJob.objects.none()
    if user.is_superuser:
        return ImportJob.objects.all()
    return ImportJob.objects.filter(created_by=user)


def study_access(user: AbstractBaseUser | AnonymousUser, slug: str) -> StudyAccess | None:
    """Return what user may do with the study slug, or None if they may not see it (or none is)."""
    if not is_researcher(user):
        return None
    members = StudyMembership.objects.filter(study=OuterRef("pk"))
    row = (
        Study.objects.filter(slug=slug)
        .annotate(
            member_role=Subquery(members.filter(user=user).values("role")[:1]),
            claimed=Exists(members),
        )
        .values("pk", "member_role", "claimed")
        .first()
    )
    if row is None:
        return None
    role = row["member_role"]
    if user.is_superuser or not row["claimed"]:
        return StudyAccess(row["pk"], role, may_write=True, may_manage_people=True)
    if role is None:
        return None
    return StudyAccess(
        row["pk"],
        role,
        may_write=role in StudyMembership.WRITERS,
        may_manage_people=role == StudyMembership.OWNER,
    )


def study_check(user: AbstractBaseUser | AnonymousUser, slug: str, *, write: bool) -> StudyAccess:
    """Return user's access to study slug; raise Http404 if unseen, StudyReadOnly if read-only."""
    access = study_access(user, slug)
    if access is None:
        raise Http404("No such study.")
    if write and not access.may_write:
        raise StudyReadOnly("This study is read-only for you: you are one of its analysts.")
    return access


def study_refusal(
    request,
    *,
    needed: str = "the study's owner and collaborators",
    held: str = "an analyst of this study (read-only)",
) -> TemplateResponse:
    """Answer 403 with the page that says which place in the study a change needs."""
    return TemplateResponse(
        request,
        "403.html",
        {"needed_role": needed, "held_roles": [held], "study_read_only": True},
        status=403,
    )


def study_required(view=None, *, write: bool | None = None):
    """Let a researcher through to a study's page if they may see it, and change it if it writes.

    write None: reading methods read, others write. True: every request writes (a page that
    changes data when opened). False: every request is a read (analysis an analyst may start).
    The view takes the study's slug as its first URL argument.
    """

    def decorator(view):
        @researcher_required
        @wraps(view)
        def checked(request, slug: str, *args, **kwargs):
            writes = request.method not in SAFE_METHODS if write is None else write
            try:
                request.study_access = study_check(request.user, slug, write=writes)
            except StudyReadOnly:
                return study_refusal(request)
            return view(request, slug, *args, **kwargs)

        return checked

    return decorator(view) if view is not None else decorator


class StudyScopedAdmin:
    """Narrow a model's admin to the studies the user may see, and its changes to theirs to change.

    Researchers are staff with every permission of the project's apps; this keeps the admin to
    the same rule as the pages. Put it before admin.ModelAdmin among the bases.
    """

    # The lookup from the admin's model to its study; "" for the study itself.
    study_path = "study"

    def _in_studies(self, queryset, request, *, write: bool = False):
        key = f"{self.study_path}__in" if self.study_path else "pk__in"
        return queryset.filter(**{key: studies_for(request.user, write=write)})

    def _may_write(self, request, obj) -> bool:
        if obj is None:
            return True
        rows = type(obj)._default_manager.filter(pk=obj.pk)
        return self._in_studies(rows, request, write=True).exists()

    def get_queryset(self, request):
        return self._in_studies(super().get_queryset(request), request)

    def has_change_permission(self, request, obj=None) -> bool:
        return super().has_change_permission(request, obj) and self._may_write(request, obj)

    def has_delete_permission(self, request, obj=None) -> bool:
        return super().has_delete_permission(request, obj) and self._may_write(request, obj)

    def formfield_for_foreignkey(self, db_field, request, **kwargs):
        if db_field.related_model is Study:
            kwargs["queryset"] = studies_for(request.user, write=True)
        return super().formfield_for_foreignkey(db_field, request, **kwargs)
