"""Participants' data rights: consent records, withdrawal and erasure, one participant's export."""

import csv
import io
import json

import pytest
from django.apps import apps
from django.core.management import call_command
from django.db import models
from django.db.models import TextField
from django.db.models.functions import Cast
from django.urls import reverse
from django.utils import timezone

from studies.lifecycle import study_close, study_reopen
from studies.memberships import ANALYST, membership_add, study_owner_give
from studies.study_services import study_duplicate
from survey import exports
from survey.entry import Entry
from survey.models import Answer, ConsentVersion, DataAudit, Event, Participant, State
from survey.selectors.dashboard import cell_loads, cell_table
from survey.selectors.exports import responses_table
from survey.services.cells import cells_sync
from survey.services.consent import consent_sha256
from survey.services.erasure import RequestRefused, participants_erase
from survey.services.participants import participant_join
from survey.views.participation import withdrawal_url
from tests.factories import ResearcherFactory
from tests.survey.factories import ENTRY_RE, Walker, prolific_codes

pytestmark = pytest.mark.django_db

PID = "5f1e2d3c4b5a69788796a5b4"


def completed(study, pid: str = PID, *, passed: bool = True) -> Walker:
    """Return a walker whose Prolific participant completed the study under pid."""
    prolific_codes(study)
    walker = Walker(study)
    walker.complete(f"?PROLIFIC_PID={pid}&STUDY_ID=s1&SESSION_ID=sess-{pid}", passed=passed)
    Event.objects.create(
        participant=walker.participant,
        step=State.LISTEN,
        kind=Event.Kind.PLAY,
        utterance=1,
        client_ms=10.0,
        server_at=timezone.now(),
    )
    return walker


def rows_holding(text: str) -> list[str]:
    """Return model.field for every text or JSON field of every model whose rows contain text."""
    found = []
    for model in apps.get_models():
        for field in model._meta.concrete_fields:
            if isinstance(field, (models.CharField, models.TextField)):
                lookup = {f"{field.attname}__contains": text}
                rows = model._default_manager.filter(**lookup)
            elif isinstance(field, models.JSONField):
                rows = model._default_manager.annotate(
                    _as_text=Cast(field.attname, output_field=TextField())
                ).filter(_as_text__contains=text)
            else:
                continue
            if rows.exists():
                found.append(f"{model._meta.label}.{field.name}")
    return found


def export_text(study) -> str:
    texts = []
    for kind in exports.KINDS:
        stream = io.StringIO()
        exports.write(kind=kind, study=study, stream=stream)
        texts.append(stream.getvalue())
    return "\n".join(texts)


# Consent records


def test_consent_records_the_text_version_its_hash_and_when(demo_study):
    walker = completed(demo_study)
    participant = walker.refresh()
    version = participant.consent_version
    assert version.version == 1
    assert version.text == demo_study.consent_text
    assert version.sha256 == consent_sha256(demo_study.consent_text)
    assert participant.consent_at is not None
    assert participant.worker_id == PID


def test_a_new_wording_is_a_new_version_and_earlier_agreements_keep_theirs(demo_study):
    first = completed(demo_study, "pid-a").refresh()
    demo_study.consent_text += "\n\nYour data is kept for one year."
    demo_study.save()
    second = completed(demo_study, "pid-b").refresh()
    third = completed(demo_study, "pid-c").refresh()
    assert first.consent_version.version == 1
    assert second.consent_version.version == third.consent_version.version == 2
    assert second.consent_version.text.endswith("kept for one year.")
    assert ConsentVersion.objects.filter(study=demo_study).count() == 2


def test_a_consent_text_changed_while_the_page_was_open_is_not_agreed_to(demo_study):
    walker = Walker(demo_study)
    signed = walker.signed_entry()
    demo_study.consent_text = "A different information sheet."
    demo_study.save()
    response = walker.client.post(
        reverse("survey:consent", args=[demo_study.slug]), {"entry": signed, "decision": "agree"}
    )
    assert response.status_code == 409
    page = response.content.decode()
    assert "changed while you were reading it" in page
    assert "A different information sheet." in page
    assert not Participant.objects.exists()
    assert not ConsentVersion.objects.exists()
    # The page shown again carries the new wording: agreeing to it works.
    again = walker.client.post(
        reverse("survey:consent", args=[demo_study.slug]),
        {"entry": ENTRY_RE.search(page).group(1), "decision": "agree"},
    )
    assert again.status_code == 302
    assert Participant.objects.get().consent_version.text == "A different information sheet."


# Erasure by a researcher


def test_erasure_asks_to_confirm_then_erases_every_row_and_export_line(demo_study, rclient):
    walker = completed(demo_study)
    other = completed(demo_study, "other-pid")
    cell = walker.participant.cell_id
    assert {row["cell"].pk: row["valid"] for row in cell_table(study=demo_study)}[cell] == 1
    url = reverse("survey:erase", args=[demo_study.slug])

    confirm = rclient.post(url, {"platform_id": f"  {PID} "})
    assert confirm.status_code == 200
    assert "Erase this participant" in confirm.content.decode()
    assert Participant.objects.filter(worker_id=PID).exists()
    assert not DataAudit.objects.exists()

    done = rclient.post(url, {"platform_id": PID, "confirm": "on"})
    assert done.status_code == 302
    assert not Participant.objects.filter(pk=walker.participant.pk).exists()
    assert not Answer.objects.filter(participant_id=walker.participant.pk).exists()
    assert not Event.objects.filter(participant_id=walker.participant.pk).exists()
    assert rows_holding(PID) == []
    assert PID not in export_text(demo_study)
    assert "other-pid" in export_text(demo_study)
    # The engine's input, which every later model run reads, holds only the other participant.
    assert list(responses_table(study=demo_study)["participant"]) == [f"P{other.participant.pk}"]
    # The valid complete reopened its place: the cell counts it no more.
    assert {row["cell"].pk: row["valid"] for row in cell_table(study=demo_study)}[cell] == (
        1 if other.participant.cell_id == cell else 0
    )
    assert cell_loads(study=demo_study, now=timezone.now()).get(cell, 0) == (
        1 if other.participant.cell_id == cell else 0
    )
    audit = DataAudit.objects.get()
    assert audit.action == DataAudit.Action.ERASURE
    assert audit.actor == rclient.researcher_name
    assert "1 valid complete(s) withdrawn" in audit.detail
    page = rclient.get(reverse("survey:data-rights", args=[demo_study.slug])).content.decode()
    assert "Erased:" in page


@pytest.fixture
def rclient(rclient, researcher):
    rclient.researcher_name = researcher.username
    return rclient


@pytest.mark.parametrize(
    ("platform_id", "message"),
    [
        ("", "Enter the participant&#x27;s Prolific or MTurk id."),
        ("x" * 101, "A platform id has at most 100 characters."),
        ("nobody-here", "No participant of this study has this platform id."),
    ],
)
@pytest.mark.parametrize("confirm", ["", "on"])
def test_a_bad_platform_id_erases_nothing(demo_study, rclient, platform_id, message, confirm):
    completed(demo_study)
    response = rclient.post(
        reverse("survey:erase", args=[demo_study.slug]),
        {"platform_id": platform_id, "confirm": confirm},
    )
    assert response.status_code == 400
    assert message in response.content.decode()
    assert Participant.objects.filter(worker_id=PID).exists()
    assert Answer.objects.count() == 2
    assert not DataAudit.objects.exists()


def test_a_withdrawn_valid_complete_reopens_its_place_for_the_next_participant(demo_study):
    prolific_codes(demo_study)
    cells = cells_sync(study=demo_study)
    now = timezone.now()
    for i, cell in enumerate(cells):  # every cell one valid complete: all equally full
        Participant.objects.create(
            study=demo_study,
            token=f"full-{i}",
            platform="prolific",
            worker_id=f"full-{i}",
            state=State.COMPLETED,
            cell=cell,
            attention_passed=True,
            completion_code=f"GVFULL{i:02d}",
            completed_at=now,
        )
    freed = cells[5]
    participants_erase(study=demo_study, platform_id="full-5", user=ResearcherFactory())
    assert cell_loads(study=demo_study, now=timezone.now()).get(freed.pk, 0) == 0
    newcomer = participant_join(
        study=demo_study, entry=Entry(platform="prolific", worker_id="next"), token="next"
    )
    assert newcomer.cell_id == freed.pk


def test_the_service_refuses_what_the_page_refuses(demo_study, researcher):
    completed(demo_study)
    for bad, message in [
        ("  ", "Enter the"),
        ("y" * 101, "at most 100"),
        ("none", "No participant"),
    ]:
        with pytest.raises(RequestRefused, match=message):
            participants_erase(study=demo_study, platform_id=bad, user=researcher)
    assert Participant.objects.count() == 1
    assert not DataAudit.objects.exists()


def test_erasure_reaches_only_its_own_study(demo_study, researcher):
    completed(demo_study)
    copy = study_duplicate(study=demo_study, slug="copy-study", title="Copy")
    elsewhere = Participant.objects.create(
        study=copy, token="t-else", platform="prolific", worker_id=PID
    )
    participants_erase(study=demo_study, platform_id=PID, user=researcher)
    assert list(Participant.objects.values_list("pk", flat=True)) == [elsewhere.pk]


def test_an_analyst_may_export_one_participant_but_not_erase(demo_study, client):
    completed(demo_study)
    owner, analyst = ResearcherFactory(), ResearcherFactory()
    study_owner_give(study=demo_study, owner=owner)
    membership_add(study=demo_study, username=analyst.username, role=ANALYST)
    client.force_login(analyst)
    page = client.get(reverse("survey:data-rights", args=[demo_study.slug])).content.decode()
    assert "data-participant-export" in page and "data-erase" not in page
    refused = client.post(
        reverse("survey:erase", args=[demo_study.slug]), {"platform_id": PID, "confirm": "on"}
    )
    assert refused.status_code == 403
    assert Participant.objects.filter(worker_id=PID).exists()
    download = client.post(
        reverse("survey:participant-export", args=[demo_study.slug]), {"platform_id": PID}
    )
    assert download.status_code == 200


# Withdrawal through the participant's own link


def test_the_finish_page_shows_a_withdrawal_link_that_erases_after_a_confirmation(demo_study):
    walker = Walker(demo_study)
    walker.complete()  # a direct link: the finish page is where it ends
    finish = walker.client.get(walker.url("finish")).content.decode()
    link = withdrawal_url(walker.participant)
    assert f'href="{link}"' in finish
    confirm = walker.client.get(link)
    assert confirm.status_code == 200
    assert "Withdraw and delete my data" in confirm.content.decode()
    assert Participant.objects.exists()

    done = walker.client.post(link)
    assert done.status_code == 200
    assert "has been deleted" in done.content.decode()
    assert not Participant.objects.exists()
    assert not Answer.objects.exists()
    audit = DataAudit.objects.get()
    assert (audit.action, audit.actor, audit.user) == (
        DataAudit.Action.WITHDRAWAL,
        "the participant",
        None,
    )
    # The cookie that led back to the participation is cleared.
    assert done.cookies[f"survey-{demo_study.slug}"].value == ""
    again = walker.client.get(link)
    assert again.status_code == 410
    assert again.client.post(link).status_code == 410
    assert DataAudit.objects.count() == 1


def test_the_withdrawal_link_works_after_the_study_closed(demo_study):
    walker = completed(demo_study)
    study_close(study=demo_study)
    link = withdrawal_url(walker.participant)
    assert walker.client.post(link).status_code == 200
    assert rows_holding(PID) == []


def test_the_demographics_page_shows_the_link_to_participants_who_leave_for_prolific(demo_study):
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    walker.consent(f"?PROLIFIC_PID={PID}")
    walker.memorise()
    walker.listen()
    walker.answer_both()
    walker.attention()
    page = walker.client.get(walker.url("demographics")).content.decode()
    assert withdrawal_url(walker.participant) in page


def test_the_technical_problem_page_shows_the_withdrawal_link(demo_study):
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    assert walker.client.post(walker.url("technical-problem")).status_code == 302
    page = walker.client.get(walker.url("problem-end")).content.decode()
    assert withdrawal_url(walker.participant) in page


def test_a_tampered_or_foreign_withdrawal_link_erases_nothing(demo_study):
    walker = completed(demo_study)
    link = withdrawal_url(walker.participant)
    assert walker.client.post(link[:-3] + "xx/").status_code == 404
    # A step URL's signature is not a withdrawal link's.
    step = walker.url("finish").split("/p/")[1].split("/")[0]
    assert walker.client.post(f"/s/{demo_study.slug}/withdraw/{step}/").status_code == 404
    assert Participant.objects.count() == 1
    assert not DataAudit.objects.exists()


# One participant's data


def test_one_participants_data_as_json_with_an_audit_record(demo_study, rclient):
    walker = completed(demo_study)
    completed(demo_study, "other-pid")
    response = rclient.post(
        reverse("survey:participant-export", args=[demo_study.slug]), {"platform_id": PID}
    )
    assert response.status_code == 200
    assert response["Content-Type"] == "application/json"
    assert "attachment" in response["Content-Disposition"]
    document = json.loads(response.content)
    (record,) = document["participations"]
    assert record["platform_ids"]["worker_id"] == PID
    assert record["platform_ids"]["platform_session_id"] == f"sess-{PID}"
    assert record["consent"]["sha256"] == consent_sha256(demo_study.consent_text)
    assert record["consent"]["version"] == 1
    assert record["demographics"] == {
        "age": 30,
        "gender": "female",
        "native_language": "English",
    }
    assert sorted(a["question"] for a in record["answers"]) == ["q1", "q2"]
    assert record["events"][-1]["kind"] == "play"
    assert record["completion_code"] == walker.refresh().completion_code
    assert "other-pid" not in response.content.decode()
    audit = DataAudit.objects.get()
    assert audit.action == DataAudit.Action.PARTICIPANT_EXPORT
    assert PID not in audit.detail


@pytest.mark.parametrize(
    ("platform_id", "message"),
    [
        ("", "Enter the participant&#x27;s Prolific or MTurk id."),
        ("z" * 101, "A platform id has at most 100 characters."),
        ("unknown", "No participant of this study has this platform id."),
    ],
)
def test_a_bad_platform_id_exports_nothing(demo_study, rclient, platform_id, message):
    completed(demo_study)
    response = rclient.post(
        reverse("survey:participant-export", args=[demo_study.slug]),
        {"platform_id": platform_id},
    )
    assert response.status_code == 400
    assert message in response.content.decode()
    assert not DataAudit.objects.exists()


# The audit log


def test_exports_and_reopenings_are_in_the_audit_log_without_any_id(demo_study, rclient):
    completed(demo_study)
    response = rclient.get(reverse("survey:export", args=[demo_study.slug, "participants"]))
    assert PID in response.content.decode()
    study_close(study=demo_study)
    study_reopen(study=demo_study, user=ResearcherFactory(username="reopener"))
    page = rclient.get(reverse("survey:audit", args=[demo_study.slug]))
    assert page.status_code == 200
    text = page.content.decode()
    assert 'data-audit-action="export"' in text
    assert "participants.csv: 1 row(s)." in text
    assert 'data-audit-action="reopen"' in text and "reopener" in text
    assert text.index('data-audit-action="reopen"') < text.index('data-audit-action="export"')
    assert PID not in text
    rows = list(csv.reader(io.StringIO(response.content.decode())))
    assert len(rows) == 2


def test_an_audit_record_outlives_the_researchers_account(demo_study, researcher):
    completed(demo_study)
    participants_erase(study=demo_study, platform_id=PID, user=researcher)
    researcher.delete()
    audit = DataAudit.objects.get()
    assert audit.user is None and audit.actor == researcher.username


def test_an_export_from_the_command_line_is_in_the_audit_log(demo_study, tmp_path):
    completed(demo_study)
    call_command("survey_export", demo_study.slug, "responses", out=str(tmp_path / "r.csv"))
    audit = DataAudit.objects.get()
    assert (audit.action, audit.actor, audit.detail) == (
        DataAudit.Action.EXPORT,
        "the command line",
        "responses.csv: 1 row(s).",
    )
