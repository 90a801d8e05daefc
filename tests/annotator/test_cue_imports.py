"""Importing cue tiers: the upload kept as a draft, each mapping rule with its message, the pages."""

import pympi
import pytest
from django.core.exceptions import ValidationError
from django.urls import reverse

from annotator import cue_imports
from annotator.cues import cue_kinds_ensure
from annotator.models import Cue, CueImportDraft, CueSource
from studies.memberships import ANALYST, membership_add, study_owner_give
from tests.factories import ResearcherFactory, SceneObjectFactory, StudyFactory
from tests.studies.timed import timed_recording

pytestmark = pytest.mark.django_db


def eaf(tiers: dict[str, list[tuple[int, int, str]]]) -> bytes:
    """Return an ELAN file holding the tiers' (start ms, end ms, value) annotations."""
    import tempfile
    from pathlib import Path

    doc = pympi.Eaf(author="test")
    doc.remove_tier("default")
    for name, rows in tiers.items():
        doc.add_tier(name)
        for start, end, value in rows:
            doc.add_annotation(name, start, end, value)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "cues.eaf"
        doc.to_file(str(path))
        return path.read_bytes()


# The gaze tier names the tube by its slug and the box by its label; "the cup" names nothing.
FILE = {
    "gaze": [(500, 1000, "tube"), (1200, 2000, "Big Box"), (2600, 3000, "the cup")],
    "Gesture": [(800, 1500, "TUBE")],
    "words": [(300 + 250 * n, 550 + 250 * n, f"w{n}") for n in range(70)],
}


@pytest.fixture
def cue_study(small_study):
    """Return small_study with a recording of 3.9 s and the kinds gaze and gesture."""
    small_study["box"].label = "Big Box"
    small_study["box"].save()
    timed_recording(small_study["monologue"])
    kinds = {k.name: k for k in cue_kinds_ensure(study=small_study["study"])}
    return {**small_study, "kinds": kinds, "user": ResearcherFactory()}


def upload(data, *, content=None, name="session.eaf"):
    return cue_imports.cue_import_upload(
        monologue=data["monologue"], user=data["user"], file_name=name, data=content or eaf(FILE)
    )


def test_the_plan_suggests_kinds_by_tier_name_and_objects_by_slug_or_label(cue_study):
    plan = cue_imports.cue_import_plan(draft=upload(cue_study))
    tiers = {t.name: t for t in plan.tiers}
    assert tiers["gaze"].suggested_kind == cue_study["kinds"]["gaze"].id
    assert tiers["Gesture"].suggested_kind == cue_study["kinds"]["gesture"].id
    # Seventy different words: no cue tier, it can only be ignored.
    assert not tiers["words"].mappable and tiers["words"].suggested_kind is None
    values = {v.value: v.suggested_object for v in plan.values}
    assert values == {
        "tube": cue_study["tube"].id,
        "Big Box": cue_study["box"].id,
        "the cup": None,
        "TUBE": cue_study["tube"].id,
    }
    assert [v.value for v in plan.unmatched] == ["the cup"]


def kinds_of(data, **extra):
    return {"gaze": data["kinds"]["gaze"].id, "Gesture": data["kinds"]["gesture"].id, **extra}


def objects_of(data, **extra):
    return {"tube": data["tube"].id, "Big Box": data["box"].id, "TUBE": data["tube"].id, **extra}


def test_confirming_a_complete_mapping_creates_one_imported_source_with_its_cues(cue_study):
    draft = upload(cue_study)
    result = cue_imports.cue_import_confirm(
        draft=draft,
        tier_kinds=kinds_of(cue_study, words=None),
        value_objects=objects_of(cue_study, **{"the cup": None}),
        user=cue_study["user"],
    )
    source = CueSource.objects.get()
    assert (source.imported_name, source.imported_by, source.annotator) == (
        "session.eaf",
        cue_study["user"],
        None,
    )
    assert (result.n_cues, result.n_ignored, result.replaced) == (3, 1, False)
    got = sorted(
        (c.kind.name, c.scene_object.slug, c.start_seconds, c.end_seconds)
        for c in Cue.objects.all()
    )
    assert got == [
        ("gaze", "box", 1.2, 2.0),
        ("gaze", "tube", 0.5, 1.0),
        ("gesture", "tube", 0.8, 1.5),
    ]
    assert not CueImportDraft.objects.exists()


def test_importing_the_same_file_name_again_replaces_that_source(cue_study):
    mapping = {"tier_kinds": kinds_of(cue_study, words=None)}
    values = objects_of(cue_study, **{"the cup": None})
    cue_imports.cue_import_confirm(
        draft=upload(cue_study), **mapping, value_objects=values, user=cue_study["user"]
    )
    first = CueSource.objects.get()
    again = eaf({"gaze": [(100, 200, "tube")]})
    result = cue_imports.cue_import_confirm(
        draft=upload(cue_study, content=again),
        tier_kinds={"gaze": cue_study["kinds"]["gaze"].id},
        value_objects={"tube": cue_study["tube"].id},
        user=cue_study["user"],
    )
    assert result.replaced
    source = CueSource.objects.get()
    assert source.pk != first.pk
    assert list(Cue.objects.values_list("start_seconds", "end_seconds")) == [(0.1, 0.2)]
    # Another file name is another cue source beside it.
    cue_imports.cue_import_confirm(
        draft=upload(cue_study, content=again, name="second.eaf"),
        tier_kinds={"gaze": cue_study["kinds"]["gaze"].id},
        value_objects={"tube": cue_study["tube"].id},
        user=cue_study["user"],
    )
    assert CueSource.objects.count() == 2


def refused(data, tier_kinds, value_objects, content=None):
    draft = upload(data, content=content)
    with pytest.raises(ValidationError) as error:
        cue_imports.cue_import_confirm(
            draft=draft, tier_kinds=tier_kinds, value_objects=value_objects, user=data["user"]
        )
    assert not CueSource.objects.exists() and not Cue.objects.exists()
    assert CueImportDraft.objects.filter(pk=draft.pk).exists()  # kept to map again
    return error.value.messages


def test_an_unmapped_value_of_a_used_tier_is_refused_and_listed(cue_study):
    messages = refused(cue_study, kinds_of(cue_study, words=None), objects_of(cue_study))
    assert messages == [
        "Choose an object or “ignore” for every value of the tiers used; not yet: “the cup”."
    ]


def test_a_tier_without_a_choice_is_refused(cue_study):
    messages = refused(
        cue_study, {"gaze": cue_study["kinds"]["gaze"].id, "words": None}, objects_of(cue_study)
    )
    assert messages[0] == "Choose a cue kind or “ignore” for the tier “Gesture”."


def test_values_only_in_ignored_tiers_need_no_object(cue_study):
    result = cue_imports.cue_import_confirm(
        draft=upload(cue_study),
        tier_kinds={"gaze": None, "Gesture": cue_study["kinds"]["gesture"].id, "words": None},
        value_objects={"TUBE": cue_study["tube"].id},
        user=cue_study["user"],
    )
    assert result.n_cues == 1


def test_every_tier_ignored_is_refused(cue_study):
    messages = refused(cue_study, {"gaze": None, "Gesture": None, "words": None}, {})
    assert messages == ["Map at least one tier to a cue kind: every tier is ignored."]


def test_every_value_ignored_is_refused(cue_study):
    messages = refused(
        cue_study,
        {"gaze": None, "Gesture": cue_study["kinds"]["gesture"].id, "words": None},
        {"TUBE": None},
    )
    assert messages == ["Nothing to import: every value of the tiers used is ignored."]


def test_a_words_tier_cannot_be_used_as_cues(cue_study):
    messages = refused(
        cue_study, kinds_of(cue_study, words=cue_study["kinds"]["gaze"].id), objects_of(cue_study)
    )
    assert messages[0] == (
        "The tier “words” has 70 different values: it is no cue tier and can only be ignored."
    )


def test_a_kind_or_object_of_another_study_is_refused(cue_study):
    other = StudyFactory(slug="other")
    foreign_kind = cue_kinds_ensure(study=other)[0]
    cup = SceneObjectFactory(study=other, slug="cup")
    messages = refused(
        cue_study,
        kinds_of(cue_study, words=None, gaze=foreign_kind.id),
        objects_of(cue_study, **{"the cup": None}),
    )
    assert messages == ["The tier “gaze” is mapped to a kind this study does not have."]
    CueImportDraft.objects.all().delete()
    messages = refused(
        cue_study, kinds_of(cue_study, words=None), objects_of(cue_study, **{"the cup": cup.id})
    )
    assert messages == ["The value “the cup” is mapped to an object of another study."]


def test_more_cues_than_one_import_takes_are_refused(cue_study, monkeypatch):
    monkeypatch.setattr(cue_imports, "MAX_IMPORTED_CUES", 2)
    messages = refused(
        cue_study, kinds_of(cue_study, words=None), objects_of(cue_study, **{"the cup": None})
    )
    assert messages == ["The tiers used hold 3 intervals to import; at most 2."]


def test_an_interval_past_the_recordings_end_is_refused(cue_study):
    late = eaf({"gaze": [(500, 1000, "tube"), (3500, 4200, "tube")]})
    messages = refused(
        cue_study, {"gaze": cue_study["kinds"]["gaze"].id}, {"tube": cue_study["tube"].id}, late
    )
    assert messages == [
        "The interval “tube” of the tier “gaze” (3.500\u20134.200 s) ends after the recording (3.900 s)."
    ]


def test_an_upload_needs_a_recording_and_a_readable_file(small_study):
    user = ResearcherFactory()
    with pytest.raises(ValidationError) as error:
        cue_imports.cue_import_upload(
            monologue=small_study["monologue"], user=user, file_name="a.eaf", data=eaf(FILE)
        )
    assert error.value.messages == [cue_imports.NO_RECORDING]
    timed_recording(small_study["monologue"])
    with pytest.raises(ValidationError) as error:
        cue_imports.cue_import_upload(
            monologue=small_study["monologue"], user=user, file_name="a.eaf", data=b"<nope"
        )
    assert error.value.messages[0].startswith("a.eaf: the file is not an ELAN .eaf file")
    assert not CueImportDraft.objects.exists()


def test_a_new_upload_replaces_the_users_earlier_draft_and_keeps_only_the_name(cue_study):
    first = upload(cue_study, name="C:\\Users\\me\\first.eaf")
    assert first.file_name == "first.eaf"
    second = upload(cue_study)
    assert list(CueImportDraft.objects.values_list("pk", flat=True)) == [second.pk]


# The pages


def page_url(study, name, *args):
    return reverse(f"annotator:{name}", args=[study.slug, *args])


@pytest.fixture
def signed_in(cue_study, client):
    client.force_login(cue_study["user"])
    return client


def post_file(client, data, content, name="session.eaf"):
    from django.core.files.uploadedfile import SimpleUploadedFile

    return client.post(
        page_url(data["study"], "cue-imports"),
        {"monologue": data["monologue"].pk, "file": SimpleUploadedFile(name, content)},
    )


def test_the_pages_upload_map_and_import(cue_study, signed_in):
    response = post_file(signed_in, cue_study, eaf(FILE))
    draft = CueImportDraft.objects.get()
    assert response.status_code == 302
    assert response["Location"] == page_url(cue_study["study"], "cue-import-map", draft.pk)
    page = signed_in.get(response["Location"])
    assert page.status_code == 200
    html = page.content.decode()
    assert "Values that name no object" in html and "“the cup”" in html
    form = {"tier-0": "", "tier-1": "", "tier-2": "ignore"}
    plan = page.context["plan"]
    for value in plan.values:
        form[f"value-{value.index}"] = str(value.suggested_object or "")
    form["tier-0"] = str(cue_study["kinds"]["gaze"].id)
    form["tier-1"] = str(cue_study["kinds"]["gesture"].id)
    refused = signed_in.post(response["Location"], form)
    assert refused.status_code == 400
    assert "not yet: “the cup”" in refused.content.decode()
    assert not CueSource.objects.exists()
    cup = next(v for v in plan.values if v.value == "the cup")
    form[f"value-{cup.index}"] = "ignore"
    done = signed_in.post(response["Location"], form, follow=True)
    assert done.status_code == 200
    assert "session.eaf imported for" in done.content.decode()
    assert Cue.objects.count() == 3


def test_a_bad_choice_on_the_mapping_page_is_refused(cue_study, signed_in):
    draft = upload(cue_study)
    response = signed_in.post(
        page_url(cue_study["study"], "cue-import-map", draft.pk), {"tier-0": "99999"}
    )
    assert response.status_code == 400
    assert "Select a valid choice" in response.content.decode()
    assert not CueSource.objects.exists()


def test_a_bad_upload_is_refused_on_the_page(cue_study, signed_in):
    response = post_file(signed_in, cue_study, b"not a file of tiers", name="notes.txt")
    assert response.status_code == 400
    assert "a Praat .TextGrid or an ELAN .eaf" in response.content.decode()
    assert not CueImportDraft.objects.exists()


def test_discarding_removes_the_draft(cue_study, signed_in):
    draft = upload(cue_study)
    signed_in.post(page_url(cue_study["study"], "cue-import-map", draft.pk), {"discard": "1"})
    assert not CueImportDraft.objects.exists()


def test_another_researchers_draft_is_not_found(cue_study, client):
    draft = upload(cue_study)
    client.force_login(ResearcherFactory())
    response = client.get(page_url(cue_study["study"], "cue-import-map", draft.pk))
    assert response.status_code == 404


def test_an_analyst_sees_the_imports_but_cannot_upload_or_remove(cue_study, client):
    analyst = ResearcherFactory()
    study_owner_give(study=cue_study["study"], owner=cue_study["user"])
    membership_add(study=cue_study["study"], username=analyst.username, role=ANALYST)
    client.force_login(analyst)
    assert client.get(page_url(cue_study["study"], "cue-imports")).status_code == 200
    assert post_file(client, cue_study, eaf(FILE)).status_code == 403
    assert not CueImportDraft.objects.exists()


def test_removing_an_imported_source_deletes_its_cues(cue_study, signed_in):
    cue_imports.cue_import_confirm(
        draft=upload(cue_study, content=eaf({"gaze": [(100, 200, "tube")]})),
        tier_kinds={"gaze": cue_study["kinds"]["gaze"].id},
        value_objects={"tube": cue_study["tube"].id},
        user=cue_study["user"],
    )
    source = CueSource.objects.get()
    response = signed_in.post(page_url(cue_study["study"], "cue-import-remove", source.pk))
    assert response.status_code == 302
    assert not CueSource.objects.exists() and not Cue.objects.exists()


def test_an_upload_for_a_monologue_of_another_study_or_too_large_is_refused(
    cue_study, signed_in, monkeypatch
):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from tests.factories import MonologueFactory

    foreign = MonologueFactory(study=StudyFactory(slug="foreign"), slug="m1", order=1)
    response = signed_in.post(
        page_url(cue_study["study"], "cue-imports"),
        {"monologue": foreign.pk, "file": SimpleUploadedFile("a.eaf", eaf(FILE))},
    )
    assert response.status_code == 400
    assert "Choose a monologue of this study." in response.content.decode()
    monkeypatch.setattr("annotator.cue_import_views.MAX_TIMING_BYTES", 100)
    response = post_file(signed_in, cue_study, eaf(FILE))
    assert response.status_code == 400
    assert "The file is larger than 0 MB." in response.content.decode()
    assert not CueImportDraft.objects.exists()
