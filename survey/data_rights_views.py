"""Participants' data rights: withdrawal through their link, and the researcher's pages for it."""

import json

from django.conf import settings as django_settings
from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from studies.access import study_required
from studies.models import Study
from survey.audit import audit_entries
from survey.errors import Withdrawn
from survey.forms import PlatformIdForm
from survey.framing import participant_page
from survey.participant_data import participants_of_platform_id
from survey.selectors.participants import participant_by_token
from survey.services.erasure import (
    NOT_FOUND,
    RequestRefused,
    participant_withdraw,
    participants_erase,
)
from survey.services.subject_access import participant_data_export
from survey.signatures import withdrawal_unsign
from survey.views.participation import cookie_name

AUDIT_PAGE_ROWS = 200


@require_http_methods(["GET", "POST"])
@participant_page
def withdraw(request: HttpRequest, slug: str, signed: str) -> HttpResponse:
    """Confirm a participant's withdrawal, then erase everything stored about them."""
    token = withdrawal_unsign(signed, slug=slug)
    if token is None:
        return render(
            request, "survey/error.html", {"message": "This link is not valid."}, status=404
        )
    participant = participant_by_token(slug=slug, token=token)
    study = participant.study if participant else Study.objects.filter(slug=slug).first()
    if participant is None:
        return render(request, "survey/withdrawn.html", {"study": study}, status=410)
    if request.method == "GET":
        return render(request, "survey/withdraw.html", {"study": study, "signed": signed})
    try:
        participant_withdraw(participant=participant)
    except Withdrawn:  # a second tab withdrew a moment ago
        return render(request, "survey/withdrawn.html", {"study": study}, status=410)
    response = render(request, "survey/withdrawn.html", {"study": study, "just_now": True})
    # The browser must not lead back to a participation that no longer exists.
    # With the cookie's SameSite, so that a framed (MTurk) browser accepts the deletion.
    response.delete_cookie(cookie_name(study), samesite=django_settings.SESSION_COOKIE_SAMESITE)
    return response


def _study(slug: str) -> Study:
    return get_object_or_404(Study, slug=slug)


@study_required
@require_GET
def data_rights(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's data-rights page: one participant's data, their erasure, the audit log."""
    study = _study(slug)
    return render(
        request,
        "survey/data_rights.html",
        {"study": study, "form": PlatformIdForm(), "audit": audit_entries(study=study, limit=10)},
    )


def _refused(request: HttpRequest, study: Study, form: PlatformIdForm, message: str = ""):
    """Render the data-rights page again with what was wrong; nothing was changed."""
    if message:
        form.add_error("platform_id", message)
    return render(
        request,
        "survey/data_rights.html",
        {"study": study, "form": form, "audit": audit_entries(study=study, limit=10)},
        status=400,
    )


@study_required(write=False)
@require_POST
def participant_download(request: HttpRequest, slug: str) -> HttpResponse:
    """Download everything stored about one participant (by platform id) as JSON."""
    study = _study(slug)
    form = PlatformIdForm(request.POST)
    if not form.is_valid():
        return _refused(request, study, form)
    try:
        document = participant_data_export(
            study=study, platform_id=form.cleaned_data["platform_id"], user=request.user
        )
    except RequestRefused as error:
        return _refused(request, study, form, error.message)
    response = HttpResponse(
        json.dumps(document, indent=2, ensure_ascii=False), content_type="application/json"
    )
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-participant.json"'
    return response


@study_required(write=True)
@require_POST
def erase(request: HttpRequest, slug: str) -> HttpResponse:
    """Show what an erasure by platform id removes; erase it once the researcher confirms."""
    study = _study(slug)
    form = PlatformIdForm(request.POST)
    if not form.is_valid():
        return _refused(request, study, form)
    platform_id = form.cleaned_data["platform_id"].strip()
    if not form.cleaned_data["confirm"]:
        participants = participants_of_platform_id(study=study, platform_id=platform_id)
        if not participants:
            return _refused(request, study, form, NOT_FOUND)
        return render(
            request,
            "survey/erase_confirm.html",
            {"study": study, "platform_id": platform_id, "participants": participants},
        )
    try:
        erasure = participants_erase(study=study, platform_id=platform_id, user=request.user)
    except RequestRefused as error:
        return _refused(request, study, form, error.message)
    messages.success(request, f"Erased: {erasure.summary()}")
    return redirect("survey:data-rights", study.slug)


@study_required
@require_GET
def audit_log(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's audit log of actions on participant data, newest first."""
    study = _study(slug)
    entries = audit_entries(study=study, limit=AUDIT_PAGE_ROWS)
    return render(
        request,
        "survey/audit.html",
        {"study": study, "entries": entries, "limit": AUDIT_PAGE_ROWS},
    )
