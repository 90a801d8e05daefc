"""The builder's people page: who owns a study, who works on it and who only reads it."""

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_http_methods

from studies.access import study_refusal, study_required
from studies.builder.forms import PeopleChangeForm
from studies.memberships import (
    ADDED_ROLES,
    ROLE_NAMES,
    MembershipRefused,
    membership_add,
    membership_remove,
    membership_role_set,
    ownership_hand,
    study_owner_give,
)
from studies.models import Study
from studies.selectors import study_members


def _change(request: HttpRequest, study: Study, data: dict) -> str:
    """Make the change the form asks for and return what was done."""
    action, username, role = data["action"], data["username"], data["role"]
    if action == "claim":
        study_owner_give(study=study, owner=request.user)
        return f"You own {study.slug} now."
    if action == "add":
        membership_add(study=study, username=username, role=role)
        return f"{username} added as {ROLE_NAMES[role].lower()}."
    if action == "role":
        membership_role_set(study=study, username=username, role=role)
        return f"{username} is {ROLE_NAMES[role].lower()} now."
    if action == "remove":
        membership_remove(study=study, username=username)
        return f"{username} removed from the study."
    ownership_hand(study=study, username=username)
    return f"{username} owns the study now; you are a collaborator."


@study_required
@require_http_methods(["GET", "POST"])
def study_people(request: HttpRequest, slug: str) -> HttpResponse:
    """List the study's members; let its owner add, change and remove them or hand ownership on."""
    study = get_object_or_404(Study, slug=slug)
    access = request.study_access
    problems: list[str] = []
    form = PeopleChangeForm(request.POST or None)
    if request.method == "POST":
        if not access.may_manage_people:
            return study_refusal(request, needed="the study's owner", held="a collaborator")
        if form.is_valid():
            try:
                done = _change(request, study, form.cleaned_data)
            except MembershipRefused as refused:
                problems = [str(refused)]
            else:
                messages.success(request, done)
                return redirect("study-people", study.slug)
        else:
            problems = [error for errors in form.errors.values() for error in errors]
    members = study_members(study=study)
    return render(
        request,
        "studies/people.html",
        {
            "study": study,
            "members": members,
            "may_manage": access.may_manage_people,
            "unclaimed": not members,
            "roles": [(role, ROLE_NAMES[role]) for role in ADDED_ROLES],
            "problems": problems,
            "posted": form.data if problems else {},
        },
        status=400 if problems else 200,
    )
