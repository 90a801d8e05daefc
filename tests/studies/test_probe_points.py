"""Probe points inside utterances: placing and removing them, their rules, bundles and readiness."""

import json
import shutil

import pytest
from django.urls import reverse

from studies.bundles import BundleError, study_export, study_import
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import ProbePoint, StudyChange
from studies.probe_points import ProbePointRefused, probe_point_add, probe_point_remove
from studies.protection import MaterialProtected
from studies.readiness import ERROR, WARNING, probe_point_findings
from studies.steps import monologue_steps, word_ends
from studies.study_services import study_duplicate
from survey.models import Cell, Participant
from tests.studies.builder_material import clean_study
from tests.studies.timed import timed_recording

pytestmark = pytest.mark.django_db

TEXT = "Take the kettle and fill it with water."
AFTER_IT = TEXT.index("fill it") + len("fill it")


@pytest.fixture
def study():
    study = clean_study()
    utterance = study.monologues.get(slug="m1").utterances.get(order=1)
    utterance.text = TEXT
    utterance.save()
    return study


def first_utterance(study):
    return study.monologues.get(slug="m1").utterances.get(order=1)


def test_word_ends_include_punctuation_and_the_last_is_the_utterance_end():
    assert word_ends("Lift it, then drop it.") == [4, 8, 13, 18, 22]


def test_a_probe_point_at_a_word_end_makes_two_steps_of_the_utterance(study, researcher):
    utterance = first_utterance(study)
    probe_point_add(utterance=utterance, offset=AFTER_IT, user=researcher)
    steps = monologue_steps(monologue=utterance.monologue)
    assert [(s.number, s.utterance, s.words) for s in steps] == [
        (1, 1, "Take the kettle and fill it"),
        (2, 1, "with water."),
        (3, 2, steps[2].text),
    ]
    assert [s.ends_utterance for s in steps] == [False, True, True]
    assert StudyChange.objects.filter(
        study=study, what=f"Placed a probe point in {utterance} after 'it'"
    ).exists()
    # Again changes nothing; removing brings back one step per utterance.
    probe_point_add(utterance=utterance, offset=AFTER_IT, user=researcher)
    assert ProbePoint.objects.count() == 1
    probe_point_remove(utterance=utterance, offset=AFTER_IT, user=researcher)
    assert len(monologue_steps(monologue=utterance.monologue)) == 2


@pytest.mark.parametrize(
    ("offset", "message"),
    [
        (AFTER_IT - 1, "a probe point goes at the end of a word inside the utterance"),
        (0, "a probe point goes at the end of a word inside the utterance"),
        (len(TEXT), "the end of the utterance is always a probe point"),
        (len(TEXT) + 5, "a probe point goes at the end of a word inside the utterance"),
    ],
)
def test_a_probe_point_elsewhere_than_a_word_end_inside_is_refused(study, offset, message):
    with pytest.raises(ProbePointRefused, match=message):
        probe_point_add(utterance=first_utterance(study), offset=offset)
    assert not ProbePoint.objects.exists()


def test_probe_points_cannot_change_while_live_nor_once_prefixes_were_assigned(study):
    utterance = first_utterance(study)
    study.status = "live"
    study.save()
    with pytest.raises(MaterialProtected, match="cannot be added while the study is live"):
        probe_point_add(utterance=utterance, offset=AFTER_IT)
    assert not ProbePoint.objects.exists()
    study.status = "closed"
    study.save()
    ProbePoint.objects.create(utterance=utterance, offset=AFTER_IT)
    cell = Cell.objects.create(study=study, monologue=utterance.monologue, prefix=1)
    Participant.objects.create(
        study=study, token="t1", platform=Participant.Platform.DIRECT, state="listen", cell=cell
    )
    with pytest.raises(MaterialProtected, match="1 participant was assigned a prefix"):
        probe_point_remove(utterance=utterance, offset=AFTER_IT)
    assert ProbePoint.objects.count() == 1


def test_the_page_places_and_removes_probe_points_with_and_without_its_script(study, rclient):
    url = reverse("study-probe-points", args=[study.slug])
    utterance = first_utterance(study)
    page = rclient.get(url).content.decode()
    assert f'value="add:{AFTER_IT}"' in page and "Probe point after “it” in utterance 1" in page
    answer = rclient.post(
        url,
        {"action": "probe-add", "utterance": utterance.pk, "offset": AFTER_IT},
        headers={"Accept": "application/json"},
    ).json()
    assert answer["ok"] and [s["words"] for s in answer["steps"]][:2] == [
        "Take the kettle and fill it",
        "with water.",
    ]
    page = rclient.get(url).content.decode()
    assert f'value="remove:{AFTER_IT}"' in page and 'aria-pressed="true"' in page
    # The gap's own button, posted without the script, removes it again.
    response = rclient.post(url, {"probe": f"remove:{AFTER_IT}", "utterance": utterance.pk})
    assert response.status_code == 302 and not ProbePoint.objects.exists()


def test_the_page_refuses_bad_input_with_the_reason(study, rclient):
    url = reverse("study-probe-points", args=[study.slug])
    utterance = first_utterance(study)
    json_answer = {"headers": {"Accept": "application/json"}}
    bad = rclient.post(
        url, {"action": "probe-add", "utterance": utterance.pk, "offset": "x"}, **json_answer
    )
    assert bad.status_code == 400 and bad.json()["error"] == "offset must be a whole number"
    inside = rclient.post(
        url, {"action": "probe-add", "utterance": utterance.pk, "offset": 3}, **json_answer
    )
    assert inside.status_code == 400 and "is not a word's end" in inside.json()["error"]
    other = clean_study()
    foreign = first_utterance(other)
    missing = rclient.post(
        url, {"action": "probe-add", "utterance": foreign.pk, "offset": 4}, **json_answer
    )
    assert missing.status_code == 404
    assert not ProbePoint.objects.exists()


def test_probe_points_travel_in_bundles_and_duplicates(tmp_path):
    # The second demo study's bundle has one, after "fill it" in m1's first utterance.
    source = tmp_path / "tea-kitchen"
    shutil.copytree(DEMO_BUNDLE.with_name("tea-kitchen"), source)
    study = study_import(directory=source, slug="copied")
    assert list(
        ProbePoint.objects.filter(utterance__monologue__study=study).values_list(
            "offset", flat=True
        )
    ) == [AFTER_IT]
    folder = tmp_path / "out"
    study_export(study=study, directory=folder)
    manifest = json.loads((folder / "study.json").read_text())
    entries = manifest["monologues"][0]["utterances"]
    assert entries[0]["probe_points"] == [AFTER_IT] and "probe_points" not in entries[1]
    twin = study_duplicate(study=study, slug="twin", title="Twin")
    assert ProbePoint.objects.filter(utterance__monologue__study=twin).count() == 1
    for wrong, message in [
        ([3, "x"], "'probe_points' must be a list of character offsets"),
        ([3], r"probe points \[3\] are not the end of a word inside the utterance"),
        ([AFTER_IT, AFTER_IT], "a probe point is listed twice"),
    ]:
        entries[0]["probe_points"] = wrong
        (folder / "study.json").write_text(json.dumps(manifest))
        with pytest.raises(BundleError, match=message):
            study_import(directory=folder, slug="bad")
    assert not type(study).objects.filter(slug="bad").exists()


def test_readiness_names_a_probe_point_inside_a_word_and_one_without_audio(study):
    utterance = first_utterance(study)
    ProbePoint.objects.create(utterance=utterance, offset=AFTER_IT)
    [finding] = probe_point_findings(study)
    assert (
        finding.level == ERROR
        and "Monologue 1 has probe points inside utterances but no recording" in finding.message
    )
    timed_recording(utterance.monologue)
    assert probe_point_findings(study) == []
    # The text changed under the probe point: it now falls inside a word.
    type(utterance).objects.filter(pk=utterance.pk).update(text="Take the kettle and fill itself.")
    findings = probe_point_findings(study)
    assert [f.level for f in findings] == [WARNING]
    assert "is not at the end of a word (“… and fill it|self.…”)" in findings[0].message
    # A step whose last word has no time cannot be cut.
    utterance.words.filter(char_start__lt=AFTER_IT).order_by("-index").update(
        start_seconds=None, end_seconds=None
    )
    findings = probe_point_findings(study)
    assert (
        findings[-1].level == ERROR
        and "Steps 1 of Monologue 1 have no audio yet" in findings[-1].message
    )
