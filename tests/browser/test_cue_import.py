"""Importing cue tiers in Chromium: an unknown value is listed and must be mapped before the
import goes through; then the agreement page's cue section and a decision there."""

import pympi
import pytest
from playwright.sync_api import expect

from annotator.cues import cue_kinds_ensure
from annotator.models import (
    AnnotationSettings,
    Cue,
    CueAdjudication,
    CueKind,
    CueSource,
    Submission,
)
from studies.models import SceneObject
from tests.browser.axe import violations
from tests.browser.test_monologue_builder import sign_in
from tests.factories import (
    AnnotatorFactory,
    MonologueFactory,
    SceneObjectFactory,
    StudyFactory,
    UtteranceFactory,
)
from tests.studies.timed import timed_recording

pytestmark = pytest.mark.django_db(transaction=True)

expect.set_options(timeout=20_000)


def cue_study():
    """Return a study of one recorded monologue (3.9 s) with an annotator's submitted cues."""
    study = StudyFactory(slug="cued")
    tube = SceneObjectFactory(study=study, slug="tube", label="Tube", order=1)
    SceneObjectFactory(study=study, slug="box", label="Box", order=2)
    monologue = MonologueFactory(study=study, slug="m1", order=1)
    UtteranceFactory(monologue=monologue, order=1, text="Take the tube and put it in the box.")
    UtteranceFactory(monologue=monologue, order=2, text="Now close it.")
    timed_recording(monologue)
    AnnotationSettings.objects.create(study=study, layers="both")
    kinds = {k.name: k for k in cue_kinds_ensure(study=study)}
    annotator = AnnotatorFactory(username="ann")
    Submission.objects.create(
        annotator=annotator,
        monologue=monologue,
        state="submitted",
        submitted_at="2026-01-01T00:00Z",
    )
    source = CueSource.objects.create(monologue=monologue, annotator=annotator)
    Cue.objects.create(
        source=source, kind=kinds["gesture"], scene_object=tube, start_seconds=0.5, end_seconds=1.0
    )
    return study


def eaf_file(path):
    doc = pympi.Eaf(author="test")
    doc.remove_tier("default")
    doc.add_tier("gaze")
    doc.add_annotation("gaze", 700, 1200, "tube")
    doc.add_annotation("gaze", 2800, 3400, "the cup")
    doc.to_file(str(path))
    return path


@pytest.mark.strict_csp
def test_an_unknown_value_must_be_mapped_before_the_import_and_agreement_follows(page, tmp_path):
    cue_study()
    sign_in(page)
    page.goto("/annotate/cued/manage/")
    page.get_by_role("link", name="Import cue tiers").click()
    row = page.locator("tr[data-monologue='m1']")
    assert violations(page) == []
    row.get_by_label("Cue tiers of m1").set_input_files(str(eaf_file(tmp_path / "take.eaf")))
    row.get_by_role("button", name="Upload and map").click()

    expect(page.get_by_role("heading", name="Map the tiers of take.eaf")).to_be_visible()
    expect(page.locator("#unmatched")).to_contain_text("“the cup”")
    gaze = CueKind.objects.get(study__slug="cued", name="gaze")
    expect(page.get_by_label("Cue kind of the tier gaze")).to_have_value(str(gaze.pk))
    tube = SceneObject.objects.get(study__slug="cued", slug="tube")
    expect(page.get_by_label("Object of the value tube")).to_have_value(str(tube.pk))
    assert violations(page) == []
    # A value whose tiers are all ignored needs no object: its row is dimmed meanwhile.
    page.get_by_label("Cue kind of the tier gaze").select_option("ignore")
    expect(page.locator("tr[data-value='the cup']")).to_have_class("unmatched unused")
    page.get_by_label("Cue kind of the tier gaze").select_option(str(gaze.pk))
    expect(page.locator("tr[data-value='the cup']")).to_have_class("unmatched")
    page.get_by_role("button", name="Import the cues").click()
    expect(page.locator("#mapping-errors")).to_contain_text(
        "Choose an object or “ignore” for every value of the tiers used; not yet: “the cup”."
    )
    assert not CueSource.objects.filter(annotator__isnull=True).exists()

    page.get_by_label("Object of the value the cup").select_option(label="Box")
    page.get_by_role("button", name="Import the cues").click()
    expect(page.locator(".messages")).to_contain_text("take.eaf imported for")
    expect(page.locator("[data-source='take.eaf']")).to_contain_text("2 cue(s)")
    imported = CueSource.objects.get(annotator__isnull=True)
    assert sorted(imported.cues.values_list("scene_object__slug", flat=True)) == ["box", "tube"]

    page.goto("/annotate/cued/agreement/")
    section = page.get_by_test_id("cue-agreement")
    expect(section.locator("#cue-kappa-overall")).not_to_have_text("—")
    item = section.locator("tr[data-cue-item='m1-1-tube']")
    expect(item.locator("[data-annotator='ann']")).to_contain_text("gesture")
    expect(section.locator("tr[data-pair]")).to_have_count(1)
    assert violations(page, context="#cue-agreement") == []
    item.get_by_role("button", name="gaze").click()
    expect(page.locator("tr[data-cue-item='m1-1-tube'] button[aria-pressed='true']")).to_have_text(
        "gaze"
    )
    assert CueAdjudication.objects.get().status == "gaze"
