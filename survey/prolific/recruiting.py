"""What the app does on Prolific: the draft, publishing, and the review that fills the cells.

Every call goes through survey.prolific.client (retried, errors in plain words), and each step
is safe to take again: a draft is found again by its internal name, a submission is acted on
only while Prolific says it awaits review, a bonus batch is paid once, and places are added only
for what the cells still lack.
"""

import hashlib
import hmac
from typing import Any

from django.conf import settings
from django.db import transaction
from django.utils import timezone

from studies.models import Study
from survey.prolific.client import ProlificClient, ProlificError
from survey.prolific.models import (
    ID_LENGTH,
    Decision,
    ProlificAction,
    ProlificLink,
    ProlificSubmission,
)
from survey.prolific.selectors import (
    EXCLUDED,
    HOLDING,
    RECRUITING,
    TECHNICAL,
    VALID,
    cells_shortfall,
    prolific_outcomes,
)
from survey.prolific.setup import action_log
from survey.selectors.settings import survey_settings_for

REJECTION_MESSAGE = (
    "Thank you for taking part. Your submission is rejected because the study's check was not "
    "passed, as the study's description says; if you think this is wrong, please message us."
)
RETURN_REASONS = [
    "The recording could not be played on your device, so the study could not be completed; "
    "please return your submission so that it does not count against you."
]


def _prolific_id(value: Any, what: str) -> str:
    """Return Prolific's id value, refused if it does not fit the database."""
    if not isinstance(value, str) or not value or len(value) > ID_LENGTH:
        raise ProlificError(f"Prolific answered {what} the app cannot store ({value!r:.80}).")
    return value


def _study_store(link: ProlificLink, study: dict) -> None:
    """Keep what Prolific says of the study on the link."""
    status = str(study.get("status") or "")[:20]
    total = study.get("total_available_places")
    taken = study.get("places_taken")
    link.status = status
    if isinstance(total, int) and total >= 0:
        link.total_places = total
    if isinstance(taken, int) and taken >= 0:
        link.places_taken = taken
    link.synced_at = timezone.now()
    link.save(
        update_fields=["status", "total_places", "places_taken", "synced_at", "prolific_study_id"]
    )


def _study_fields(link: ProlificLink, study_url: str, places: int) -> dict:
    """Return the draft study Prolific is asked to create, with the study's completion codes."""
    codes = survey_settings_for(study=link.study)
    review = [{"action": "MANUALLY_REVIEW"}]
    return {
        "name": link.name,
        "internal_name": link.internal_name,
        "description": link.description,
        "external_study_url": study_url,
        "prolific_id_option": "url_parameters",
        "completion_codes": [
            {"code": codes.prolific_code_valid, "code_type": "COMPLETED", "actions": review},
            {"code": codes.prolific_code_excluded, "code_type": "OTHER", "actions": review},
            {"code": codes.prolific_code_technical, "code_type": "OTHER", "actions": review},
            # Prolific asks for a code of its own for participants screened out (the headphone
            # test); it is sent only when the study has one.
            *(
                [
                    {
                        "code": codes.prolific_code_screened_out,
                        "code_type": "SCREENED_OUT",
                        "actions": review,
                    }
                ]
                if codes.prolific_code_screened_out
                else []
            ),
        ],
        "total_available_places": places,
        "estimated_completion_time": link.estimated_minutes,
        "reward": link.reward_minor,
        "device_compatibility": ["desktop", "tablet", "mobile"],
    }


def study_create(*, link: ProlificLink, client: ProlificClient, study_url: str, user=None) -> None:
    """Create the draft study with places = cells x target; a draft made before is taken again."""
    if link.prolific_study_id:
        return
    _, cells = cells_shortfall(study=link.study)
    target = survey_settings_for(study=link.study).target_per_cell
    places = cells * target
    found = next(
        (s for s in client.studies() if s.get("internal_name") == link.internal_name), None
    )
    if found is not None:
        how = "found on Prolific (made before an answer was lost)"
    else:
        found = client.study_create(_study_fields(link, study_url, places))
        how = "created"
    link.prolific_study_id = _prolific_id(found.get("id"), "a study id")
    _study_store(link, found)
    action_log(
        link,
        ProlificAction.Kind.CREATE,
        f"Draft study {link.prolific_study_id} {how}: {link.total_places} places "
        f"({cells} cells x {target}).",
        count=link.total_places,
        user=user,
    )


def study_publish(*, link: ProlificLink, client: ProlificClient, user=None) -> None:
    """Publish the draft (nothing is sent if Prolific says it is published already)."""
    study = client.study(link.prolific_study_id)
    if study.get("status") == "UNPUBLISHED":
        study = client.study_transition(link.prolific_study_id, "PUBLISH")
        action_log(
            link, ProlificAction.Kind.PUBLISH, "Study published: participants can join.", user=user
        )
    _study_store(link, study)


def erased_key(value: str) -> str:
    """Return what stands for a forgotten participant's Prolific id: a keyed hash, not the id."""
    digest = hmac.new(settings.SECRET_KEY.encode(), value.encode(), hashlib.sha256)
    return f"erased:{digest.hexdigest()[:40]}"


@transaction.atomic
def prolific_participant_forget(*, study: Study, participant_id: str) -> int:
    """Replace a withdrawn participant's Prolific ids in the study's submissions by keyed hashes.

    The next reviews recognise the submission by its hash and leave it alone, so the ids are
    never stored again; the log says only that a submission was forgotten. Returns how many.
    """
    link = ProlificLink.objects.filter(study=study).first()
    if link is None or not participant_id:
        return 0
    rows = list(link.submissions.select_for_update().filter(participant_id=participant_id))
    for row in rows:
        row.participant_id = erased_key(row.participant_id)
        row.submission_id = erased_key(row.submission_id)
        row.study_code = ""
    ProlificSubmission.objects.bulk_update(rows, ["participant_id", "submission_id", "study_code"])
    if rows:
        action_log(
            link, ProlificAction.Kind.REVIEW, "A withdrawn participant's submission was forgotten."
        )
    return len(rows)


def _submissions_store(link: ProlificLink, listed: list[dict]) -> dict[str, ProlificSubmission]:
    """Store Prolific's submissions (new rows, changed statuses); return them by submission id.

    A forgotten participant's submission (see prolific_participant_forget) is left out.
    """
    rows = {row.submission_id: row for row in link.submissions.all()}
    new, changed = [], []
    for item in listed:
        sid = _prolific_id(item.get("id"), "a submission id")
        if sid not in rows and erased_key(sid) in rows:
            continue
        status = str(item.get("status") or "")[:20]
        code = str(item.get("study_code") or "")[:40]
        row = rows.get(sid)
        if row is None:
            pid = _prolific_id(item.get("participant_id"), "a participant id")
            row = ProlificSubmission(
                link=link, submission_id=sid, participant_id=pid, status=status, study_code=code
            )
            rows[sid] = row
            new.append(row)
        elif (row.status, row.study_code) != (status, code):
            row.status, row.study_code = status, code
            changed.append(row)
    ProlificSubmission.objects.bulk_create(new, batch_size=500)
    ProlificSubmission.objects.bulk_update(changed, ["status", "study_code"], batch_size=500)
    return rows


def _decided(rows: list[ProlificSubmission], decision: str, status: str | None = None) -> None:
    now = timezone.now()
    for row in rows:
        row.decision, row.decided_at = decision, now
        if status:
            row.status = status
    ProlificSubmission.objects.bulk_update(
        rows, ["decision", "decided_at", "status"], batch_size=500
    )


def _approve(link: ProlificLink, client: ProlificClient, rows: list[ProlificSubmission]) -> int:
    """Approve rows on Prolific; after a refusal, approve those still awaiting review once."""
    ids = [row.submission_id for row in rows]
    try:
        client.submissions_bulk_approve(link.prolific_study_id, ids)
    except ProlificError as error:
        if error.status != 400:
            raise
        # Some were approved meanwhile (on Prolific, or by a call whose answer was lost).
        listed = {s.get("id"): s.get("status") for s in client.submissions(link.prolific_study_id)}
        still = [row for row in rows if listed.get(row.submission_id) == "AWAITING REVIEW"]
        if still:
            client.submissions_bulk_approve(
                link.prolific_study_id, [r.submission_id for r in still]
            )
        rows = [
            row for row in rows if listed.get(row.submission_id) in ("AWAITING REVIEW", "APPROVED")
        ]
    _decided(rows, Decision.APPROVE, "APPROVED")
    return len(rows)


def _one_by_one(
    link: ProlificLink, client: ProlificClient, rows: list[ProlificSubmission], decision: str
) -> int:
    """Reject rows, or ask them to return, one call each; a row done already counts as done."""
    done = []
    for row in rows:
        try:
            if decision == Decision.REJECT:
                client.submission_transition(
                    row.submission_id,
                    {
                        "action": "REJECT",
                        "message": REJECTION_MESSAGE,
                        "rejection_category": "FAILED_CHECK",
                    },
                )
            else:
                client.submission_request_return(row.submission_id, RETURN_REASONS)
        except ProlificError as error:
            if error.status != 400:
                raise
            now = client.submission(row.submission_id)
            if not (
                (decision == Decision.REJECT and now.get("status") == "REJECTED")
                or (decision == Decision.RETURN and now.get("return_requested"))
            ):
                raise
        done.append(row)
    _decided(done, decision, "REJECTED" if decision == Decision.REJECT else None)
    return len(done)


def _bonuses_pay(link: ProlificLink, client: ProlificClient, valid: set[str]) -> int:
    """Pay the bonus to every approved valid complete not paid yet; each batch is paid once."""
    unpaid = list(
        link.submissions.filter(
            status="APPROVED", bonus_paid_at__isnull=True, participant_id__in=valid
        )
    )
    fresh = [row for row in unpaid if not row.bonus_payment_id]
    if fresh and link.bonus_minor:
        batch = client.bonus_create(
            link.prolific_study_id, [(row.participant_id, link.bonus_minor) for row in fresh]
        )
        batch_id = _prolific_id((batch or {}).get("id"), "a bonus payment id")
        for row in fresh:
            row.bonus_payment_id, row.bonus_minor = batch_id, link.bonus_minor
        # Noted before paying: a payment whose answer is lost is paid again by its id, not anew.
        ProlificSubmission.objects.bulk_update(
            fresh, ["bonus_payment_id", "bonus_minor"], batch_size=500
        )
    paid = 0
    for batch_id in sorted({row.bonus_payment_id for row in unpaid if row.bonus_payment_id}):
        try:
            client.bonus_pay(batch_id)
        except ProlificError as error:
            if error.status != 400:  # 400: paid already
                raise
        count = link.submissions.filter(
            bonus_payment_id=batch_id, bonus_paid_at__isnull=True
        ).update(bonus_paid_at=timezone.now())
        paid += count
    return paid


def submissions_review(
    *, link: ProlificLink, client: ProlificClient, progress=None, user=None
) -> dict:
    """Read the study's submissions, act on the new ones as set, pay bonuses, top up the places.

    Valid completes are approved; excluded and technical-problem ones get the researcher's
    choice; the rest (no finished participation in the app) are left for the researcher.
    Places are added when the cells still lack completes beyond the places still open, so
    expired reservations and excluded participants are made up for. Returns the counts.
    """
    progress = progress or (lambda done, total, stage: None)
    study = link.study
    progress(0, 4, "reading the submissions")
    _study_store(link, client.study(link.prolific_study_id))
    rows = _submissions_store(link, list(client.submissions(link.prolific_study_id)))
    waiting = [row for row in rows.values() if row.status == "AWAITING REVIEW" and not row.decision]
    outcomes = prolific_outcomes(
        study=study, participant_ids=[r.participant_id for r in rows.values()]
    )
    plan: dict[str, list[ProlificSubmission]] = {d: [] for d in Decision.values}
    for row in waiting:
        outcome = outcomes.get(row.participant_id)
        decision = {
            VALID: Decision.APPROVE,
            EXCLUDED: link.excluded_action,
            TECHNICAL: link.technical_action,
        }.get(outcome, Decision.LEAVE)
        plan[decision].append(row)
    counts = {"read": len(rows)}
    progress(1, 4, "approving and marking")
    if plan[Decision.APPROVE]:
        counts["approved"] = _approve(link, client, plan[Decision.APPROVE])
        others = sum(1 for r in plan[Decision.APPROVE] if outcomes.get(r.participant_id) != VALID)
        why = f" ({others} of them excluded or with a technical problem, as set)" if others else ""
        action_log(
            link,
            ProlificAction.Kind.APPROVE,
            f"{counts['approved']} submissions approved{why}.",
            count=counts["approved"],
            user=user,
        )
    for decision, kind, words in (
        (Decision.REJECT, ProlificAction.Kind.REJECT, "submissions rejected"),
        (Decision.RETURN, ProlificAction.Kind.RETURN, "participants asked to return the study"),
    ):
        if plan[decision]:
            counts[decision] = _one_by_one(link, client, plan[decision], decision)
            action_log(
                link, kind, f"{counts[decision]} {words}.", count=counts[decision], user=user
            )
    progress(2, 4, "paying bonuses")
    valid = {pid for pid, outcome in outcomes.items() if outcome == VALID}
    if (
        link.bonus_minor
        or link.submissions.exclude(bonus_payment_id="").filter(bonus_paid_at__isnull=True).exists()
    ):
        paid = _bonuses_pay(link, client, valid)
        if paid:
            counts["bonuses"] = paid
            action_log(
                link,
                ProlificAction.Kind.BONUS,
                f"Bonuses paid to {paid} participants ({link.bonus_minor / 100:.2f} each).",
                count=paid,
                user=user,
            )
    progress(3, 4, "filling the cells")
    counts["places_added"] = _places_top_up(link, client, user=user)
    counts["left"] = len(plan[Decision.LEAVE])
    holding = sum(1 for row in rows.values() if row.status in HOLDING)
    action_log(
        link,
        ProlificAction.Kind.REVIEW,
        f"{len(rows)} submissions read ({holding} holding a place); "
        f"{counts['left']} left for you to review.",
        count=len(rows),
        user=user,
    )
    progress(4, 4, "done")
    return counts


def _places_top_up(link: ProlificLink, client: ProlificClient, *, user=None) -> int:
    """Add the places the cells still lack beyond those still open; return how many were added."""
    if link.status not in RECRUITING:
        return 0
    shortfall, _ = cells_shortfall(study=link.study)
    holding = link.submissions.filter(status__in=HOLDING).count()
    open_places = max(0, link.total_places - holding)
    missing = shortfall - open_places
    if missing <= 0:
        return 0
    study = client.study_places(link.prolific_study_id, link.total_places + missing)
    _study_store(link, study)
    action_log(
        link,
        ProlificAction.Kind.PLACES,
        f"{missing} places added (now {link.total_places}): the cells lack {shortfall} valid "
        f"completes and {open_places} places were open.",
        count=missing,
        user=user,
    )
    return missing
