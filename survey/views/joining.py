"""Participant pages before the first step: the entry, the consent and the study that is not open."""

import secrets
from dataclasses import replace

from django.http import (
    Http404,
    HttpRequest,
    HttpResponse,
)
from django.shortcuts import redirect, render
from django.views.decorators.http import require_GET, require_POST

from studies.models import Study
from survey.entry import Entry
from survey.errors import EntryError, NotOpen, Refused, StepError
from survey.forms import ConsentForm, entry_from_query, is_mturk_preview
from survey.framing import participant_page
from survey.models import (
    Participant,
    State,
)
from survey.rating_selectors import (
    rating_on,
    status_on,
)
from survey.selectors.participants import entry_check, participant_of_worker
from survey.selectors.settings import study_for_participants, study_problems, survey_settings_for
from survey.selectors.steps import participant_progress
from survey.services.consent import ConsentChanged, consent_sha256
from survey.services.participants import (
    decline_record,
    participant_join,
)
from survey.signatures import entry_sign, entry_unsign
from survey.throttles import entry_throttled
from survey.views.participation import remember, remembered, step_url


def _participants_study(slug: str) -> Study:
    """Return the study slug as its participant pages load it, or raise Http404."""
    study = study_for_participants(slug=slug)
    if study is None:
        raise Http404("No such study.")
    return study


@require_GET
@participant_page
@entry_throttled
def entry(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the study's welcome and consent page for a platform, direct or test-run link."""
    study = _participants_study(slug)
    if study.status != Study.LIVE and "test" not in request.GET:
        return _entry_not_live(request, study)
    if study_problems(study=study):
        return render(
            request,
            "survey/error.html",
            {"study": study, "message": "This study is not open yet. Please try again later."},
            status=503,
        )
    if is_mturk_preview(request.GET):
        return render(request, "survey/preview.html", {"study": study})
    try:
        entry_data = entry_from_query(request.GET, study=study)
    except EntryError as error:
        return render(request, "survey/error.html", {"message": str(error)}, status=400)
    known = remembered(request, study)
    if known is not None and (not entry_data.worker_id or known.worker_id == entry_data.worker_id):
        return redirect(step_url(known))
    try:
        existing = entry_check(study=study, entry=entry_data)
    except Refused as refusal:
        return render(request, "survey/refused.html", {"study": study, "message": refusal.message})
    if existing is not None:
        return remember(redirect(step_url(existing)), existing)
    return consent_page(request, study, entry_data)


def consent_page(
    request: HttpRequest, study: Study, entry_data: Entry, *, changed: str = ""
) -> HttpResponse:
    """Render the consent page, its form signed with the text it shows (changed: why again)."""
    # The signed hash lets the agreement record exactly the wording this page showed.
    entry_data = replace(entry_data, consent_sha256=consent_sha256(study.consent_text))
    signed = entry_sign(entry_data, secrets.token_urlsafe(24), study=study)
    return render(
        request,
        "survey/consent.html",
        {
            "study": study,
            "form": ConsentForm(initial={"entry": signed}),
            "entry": entry_data,
            "changed": changed,
            "progress": participant_progress(
                state=State.CONSENT,
                audio_check=survey_settings_for(study=study).audio_check,
                questions=status_on(study=study),
                rating=rating_on(study=study),
                headphone_screen=survey_settings_for(study=study).headphone_screen,
            ),
        },
        status=409 if changed else 200,
    )


# Where a participant goes when the study is not open: Prolific's own page, where they return it.
PROLIFIC_HOME = "https://app.prolific.com/"


def _entry_not_live(request: HttpRequest, study: Study) -> HttpResponse:
    """Send a returning participant of a draft or closed study on, and tell a newcomer why not."""
    if is_mturk_preview(request.GET):
        return render(request, "survey/preview.html", {"study": study, "not_open": study.status})
    known = remembered(request, study)
    if known is not None:
        return redirect(step_url(known))
    try:
        entry_data = entry_from_query(request.GET, study=study)
    except EntryError:
        entry_data = None
    if entry_data is not None:
        existing = participant_of_worker(
            study=study, platform=entry_data.platform, worker_id=entry_data.worker_id
        )
        if existing is not None:
            return remember(redirect(step_url(existing)), existing)
    platform = entry_data.platform if entry_data else Participant.Platform.DIRECT
    return not_open(request, study, status=study.status, platform=platform)


def not_open(request: HttpRequest, study: Study, *, status: str, platform: str) -> HttpResponse:
    """Tell a newcomer that study is a draft or closed, with the way back to their platform."""
    return render(
        request,
        "survey/not_open.html",
        {
            "study": study,
            "closed": status == Study.CLOSED,
            "platform": platform,
            "prolific_home": PROLIFIC_HOME,
        },
        # A draft opens later (try again); a closed study is over.
        status=503 if status == Study.DRAFT else 200,
    )


@require_POST
@participant_page
def consent(request: HttpRequest, slug: str) -> HttpResponse:
    """Start the participation of a participant who agreed, or count a decline."""
    study = _participants_study(slug)
    try:
        posted = ConsentForm.posted(request.POST)
        entry_data, token = entry_unsign(posted["entry"], study=study)
    except (StepError, EntryError) as error:
        return render(request, "survey/error.html", {"message": str(error)}, status=400)
    if posted["decision"] == "decline":
        decline_record(study=study)
        return render(request, "survey/declined.html", {"study": study})
    try:
        participant = participant_join(study=study, entry=entry_data, token=token)
    except ConsentChanged as changed:
        return consent_page(request, study, entry_data, changed=changed.message)
    except NotOpen as refusal:
        return not_open(request, study, status=refusal.status, platform=entry_data.platform)
    except Refused as refusal:
        return render(request, "survey/refused.html", {"study": study, "message": refusal.message})
    except StepError as error:
        return render(request, "survey/error.html", {"message": error.message}, status=400)
    return remember(redirect(step_url(participant)), participant)
