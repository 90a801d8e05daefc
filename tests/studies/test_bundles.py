"""Study bundles: export and import round-trip, and every bad bundle is refused whole."""

import json
import shutil
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from studies.bundles import BundleError, study_export, study_import, study_to_dict
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import Monologue, SceneObject, Study, Utterance

pytestmark = pytest.mark.django_db


@pytest.fixture
def bundle(tmp_path) -> Path:
    """Return a writable copy of the demo bundle."""
    target = tmp_path / "bundle"
    shutil.copytree(DEMO_BUNDLE, target)
    return target


def edit_manifest(bundle: Path, change) -> None:
    manifest = json.loads((bundle / "study.json").read_text())
    change(manifest)
    (bundle / "study.json").write_text(json.dumps(manifest))


def media_files(settings) -> list[Path]:
    root = Path(settings.MEDIA_ROOT)
    return [p for p in root.rglob("*") if p.is_file()] if root.exists() else []


def test_round_trip_gives_the_same_study(tmp_path, bundle):
    study = study_import(directory=bundle)
    exported = tmp_path / "exported"
    study_export(study=study, directory=exported)
    original = study_to_dict(study)
    files = {
        p.relative_to(exported): p.read_bytes()
        for p in (exported / "media").rglob("*")
        if p.is_file()
    }
    study.delete()

    again = study_import(directory=exported)

    assert study_to_dict(again) == original
    re_exported = tmp_path / "re-exported"
    study_export(study=again, directory=re_exported)
    assert {
        p.relative_to(re_exported): p.read_bytes()
        for p in (re_exported / "media").rglob("*")
        if p.is_file()
    } == files
    assert len(files) == 1 + 16 + 3  # scene, one audio per utterance, distractors


def test_demo_bundle_imports_the_papers_task(bundle):
    study = study_import(directory=bundle)
    assert study.scene.width == 800 and study.scene.height == 500
    assert [o.slug for o in study.scene_objects.all()] == [
        "tube-1", "tube-2", "connection", "box", "holder-1", "holder-2", "learner", "teacher",
    ]  # fmt: skip
    m1 = study.monologues.get(slug="m1")
    assert [u.text for u in m1.utterances.all()] == [
        "You must take the tube with your right hand.",
        "And insert it in at the yellow-green connection here.",
        "Put it on the tube.",
        "Again, with your right hand insert it here in the holder.",
    ]
    assert Utterance.objects.filter(monologue__study=study).exclude(audio="").count() == 16
    assert study.distractors.count() == 3


def test_import_under_another_slug(bundle):
    study_import(directory=bundle)
    copy = study_import(directory=bundle, slug="ofai-tube-copy")
    assert copy.scene_objects.count() == 8


def assert_refused(bundle: Path, settings, *messages: str) -> None:
    with pytest.raises(BundleError) as error:
        study_import(directory=bundle)
    for message in messages:
        assert any(message in problem for problem in error.value.problems), error.value.problems
    assert not Study.objects.filter(slug="ofai-tube").exists()
    assert not SceneObject.objects.exists() and not Monologue.objects.exists()
    assert media_files(settings) == []


def test_missing_file(bundle, settings):
    (bundle / "media" / "audio" / "m2-3.ogg").unlink()
    assert_refused(
        bundle,
        settings,
        "study.json: monologues[1].utterances[2].audio: file 'media/audio/m2-3.ogg' is missing",
    )


def test_unknown_object_in_hotspots(bundle, settings):
    edit_manifest(bundle, lambda m: m["hotspots"].update({"ladder": [[0, 0], [1, 0], [1, 1]]}))
    assert_refused(bundle, settings, "study.json: hotspots.ladder: unknown object")


def test_object_without_hotspot(bundle, settings):
    edit_manifest(bundle, lambda m: m["hotspots"].pop("box"))
    assert_refused(bundle, settings, "study.json: hotspots.box: the object has no hotspot polygon")


def test_bad_polygon(bundle, settings):
    edit_manifest(bundle, lambda m: m["hotspots"].update({"box": [[0.1, 0.1], [1.5, 0.2]]}))
    assert_refused(
        bundle,
        settings,
        "hotspots.box: the polygon needs at least 3 points, it has 2",
        "hotspots.box: point 2 [1.5, 0.2] lies outside the image",
    )


def test_duplicate_object_slug(bundle, settings):
    edit_manifest(bundle, lambda m: m["objects"][1].update({"slug": "tube-1"}))
    assert_refused(bundle, settings, "study.json: objects: duplicate object slug 'tube-1'")


def test_duplicate_monologue_slug(bundle, settings):
    edit_manifest(bundle, lambda m: m["monologues"][3].update({"slug": "m1"}))
    assert_refused(bundle, settings, "study.json: monologues: duplicate monologue slug 'm1'")


def test_existing_study_slug(bundle, settings):
    study_import(directory=bundle)
    count = SceneObject.objects.count()
    with pytest.raises(BundleError, match="a study with slug 'ofai-tube' already exists"):
        study_import(directory=bundle)
    assert SceneObject.objects.count() == count


def test_bad_json(bundle, settings):
    (bundle / "study.json").write_text('{"schema": "givenness.study/1",\n "study": }')
    assert_refused(bundle, settings, "study.json: line 2, column 11: bad JSON: Expecting value")


def test_wrong_schema_version(bundle, settings):
    edit_manifest(bundle, lambda m: m.update({"schema": "givenness.study/99"}))
    assert_refused(
        bundle, settings, "schema: expected 'givenness.study/1', found 'givenness.study/99'"
    )


def test_gap_in_utterance_orders(bundle, settings):
    edit_manifest(bundle, lambda m: m["monologues"][0]["utterances"][3].update({"order": 7}))
    assert_refused(bundle, settings, "monologues[0]: utterance orders must be 1..4")


def test_unreadable_scene_image(bundle, settings):
    (bundle / "media" / "scene.svg").write_text("<svg")
    assert_refused(bundle, settings, "scene.image: media/scene.svg: neither a PNG nor")


def test_path_outside_the_bundle(bundle, settings):
    edit_manifest(bundle, lambda m: m["scene"].update({"image": "../../etc/passwd.svg"}))
    assert_refused(bundle, settings, "must be a path inside the bundle")


def test_several_problems_are_all_reported(bundle, settings):
    def break_things(manifest):
        manifest["objects"][0]["colour"] = "blue"
        manifest["monologues"][0]["utterances"][0]["text"] = ""

    edit_manifest(bundle, break_things)
    assert_refused(
        bundle,
        settings,
        "objects[0]: colour 'blue' is not of the form #rrggbb",
        "monologues[0].utterances[0]: 'text' must not be empty",
    )


def test_no_manifest(tmp_path, settings):
    assert_refused(tmp_path, settings, "no study.json in this folder")


def test_import_command_reports_each_problem(bundle, capsys):
    edit_manifest(bundle, lambda m: m["hotspots"].update({"ladder": [[0, 0], [1, 0], [1, 1]]}))
    (bundle / "media" / "scene.svg").unlink()
    with pytest.raises(CommandError, match=r"2 problem\(s\) in the bundle; nothing was imported"):
        call_command("study_import", str(bundle))
    err = capsys.readouterr().err.splitlines()
    assert "study.json: scene.image: file 'media/scene.svg' is missing from the bundle" in err
    assert "study.json: hotspots.ladder: unknown object: no entry in 'objects'" in err
    assert not Study.objects.exists()


def test_export_and_import_commands(tmp_path, bundle, capsys):
    call_command("study_import", str(bundle))
    call_command("study_export", "ofai-tube", str(tmp_path / "out"))
    assert json.loads((tmp_path / "out" / "study.json").read_text())["study"]["slug"] == "ofai-tube"
    call_command("study_import", str(tmp_path / "out"), "--slug", "copy")
    assert Study.objects.count() == 2


def test_export_command_unknown_study(tmp_path):
    with pytest.raises(CommandError, match="no study with slug 'nope'"):
        call_command("study_export", "nope", str(tmp_path))
