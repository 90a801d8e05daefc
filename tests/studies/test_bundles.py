"""Study bundles: export and import round-trip, and every bad bundle is refused whole."""

import json
import os
import shutil
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from studies.bundles import BundleError, study_export, study_import, study_to_dict
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import Monologue, SceneObject, Study, Utterance
from tests.media import m4a_silence, mp3_silence, raster, wav_silence, webm_audio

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
    # scene, one audio per utterance, a recording and its TextGrid per monologue, distractors
    assert len(files) == 1 + 16 + 4 + 4 + 3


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


def test_a_slug_naming_a_builder_page_is_refused(bundle, settings):
    edit_manifest(bundle, lambda m: m["study"].update({"slug": "import"}))
    assert_refused(
        bundle, settings, "study.json: study.slug: 'import' names a page of the study builder"
    )


def test_existing_study_slug(bundle, settings):
    study_import(directory=bundle)
    count = SceneObject.objects.count()
    with pytest.raises(BundleError, match="a study with slug 'ofai-tube' already exists"):
        study_import(directory=bundle)
    assert SceneObject.objects.count() == count


def test_bad_json(bundle, settings):
    (bundle / "study.json").write_text('{"schema": "givenness.study/1",\n "study": }')
    assert_refused(bundle, settings, "study.json: ", "Expecting value: line 2 column 11")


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
    assert_refused(bundle, settings, "scene.image: media/scene.svg: not a well-formed SVG")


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
        "objects[0]: 'colour': 'blue' is not a colour of the form #rrggbb",
        "monologues[0].utterances[0]: 'text' must not be empty",
    )


def test_no_manifest(tmp_path, settings):
    assert_refused(tmp_path, settings, "study.json is missing from the bundle")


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
    with pytest.raises(CommandError, match="No study with the slug 'nope'"):
        call_command("study_export", "nope", str(tmp_path))


# --- Paths are resolved, and only regular files inside the bundle are read ------------------


def test_symlink_to_a_file_outside_is_refused(tmp_path, bundle, settings):
    secret = tmp_path / "secret.ogg"
    secret.write_bytes((bundle / "media" / "audio" / "m1-1.ogg").read_bytes())
    target = bundle / "media" / "audio" / "m1-1.ogg"
    target.unlink()
    target.symlink_to(secret)
    assert_refused(
        bundle,
        settings,
        "study.json: monologues[0].utterances[0].audio: file 'media/audio/m1-1.ogg' leads "
        "outside the bundle folder once resolved",
    )


def test_symlinked_folder_to_outside_is_refused(tmp_path, bundle, settings):
    outside = tmp_path / "elsewhere"
    shutil.move(bundle / "media" / "distractors", outside)
    (bundle / "media" / "distractors").symlink_to(outside, target_is_directory=True)
    assert_refused(
        bundle, settings, "distractors[0]: file 'media/distractors/kitchen.svg' leads outside"
    )


def test_symlinked_manifest_is_refused(tmp_path, bundle, settings):
    outside = tmp_path / "study.json"
    shutil.move(bundle / "study.json", outside)
    (bundle / "study.json").symlink_to(outside)
    assert_refused(bundle, settings, "study.json leads outside the bundle folder")


def test_symlink_inside_the_bundle_is_followed(bundle):
    target = bundle / "media" / "audio" / "m1-2.ogg"
    target.unlink()
    target.symlink_to(bundle / "media" / "audio" / "m1-1.ogg")
    study = study_import(directory=bundle)
    assert study.monologues.get(slug="m1").utterances.get(order=2).audio


def test_hard_link_is_refused(tmp_path, bundle, settings):
    outside = tmp_path / "outside.svg"
    outside.write_bytes((bundle / "media" / "scene.svg").read_bytes())
    (bundle / "media" / "scene.svg").unlink()
    os.link(outside, bundle / "media" / "scene.svg")
    assert_refused(
        bundle,
        settings,
        "scene.image: file 'media/scene.svg' has 2 hard links, so it may be a file from outside",
    )


def test_fifo_and_devices_are_refused(bundle, settings):
    (bundle / "media" / "scene.svg").unlink()
    os.mkfifo(bundle / "media" / "scene.svg")
    audio = bundle / "media" / "audio" / "m1-1.ogg"
    audio.unlink()
    audio.symlink_to("/dev/zero")
    assert_refused(
        bundle,
        settings,
        "scene.image: file 'media/scene.svg' is not a regular file",
        "utterances[0].audio: file 'media/audio/m1-1.ogg' leads outside the bundle folder",
    )


def test_path_with_nul_is_refused(bundle, settings):
    edit_manifest(bundle, lambda m: m["scene"].update({"image": "media/scene.svg\x00.png"}))
    assert_refused(bundle, settings, "must be a path inside the bundle")


# --- Media are checked by their content --------------------------------------------------


def test_svg_with_script_is_refused(bundle, settings):
    (bundle / "media" / "distractors" / "shelf.svg").write_bytes(
        b'<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
        b"<script>fetch('/admin/authtoken/')</script></svg>"
    )
    assert_refused(
        bundle,
        settings,
        "distractors[1]: media/distractors/shelf.svg: the SVG holds a <script> element",
    )


def test_html_named_as_an_image_is_refused(bundle, settings):
    (bundle / "media" / "page.html").write_text("<script>alert(1)</script>")
    edit_manifest(bundle, lambda m: m["distractors"][0].update({"image": "media/page.html"}))
    assert_refused(
        bundle, settings, "distractors[0]: media/page.html: an image must be one of .jpeg, .jpg"
    )


def test_scene_of_absurd_size_is_refused(bundle, settings):
    (bundle / "media" / "scene.svg").write_bytes(
        b'<svg xmlns="http://www.w3.org/2000/svg" width="99999999999" height="500"/>'
    )
    (bundle / "media" / "distractors" / "shelf.svg").write_bytes(
        b'<svg xmlns="http://www.w3.org/2000/svg" width="800" height="0.4"/>'
    )
    assert_refused(
        bundle,
        settings,
        "scene.image: media/scene.svg: the image is 99999999999 x 500 px; at most 50,000,000",
        "distractors[1]: media/distractors/shelf.svg: the image is 800 x 0.4 px; it must be "
        "at least 1 px each way",
    )


def test_photographs_and_every_audio_format_are_imported(bundle):
    (bundle / "media" / "scene.svg").unlink()
    (bundle / "media" / "scene.jpg").write_bytes(raster(800, 500, "JPEG"))
    (bundle / "media" / "audio" / "m1-1.mp3").write_bytes(mp3_silence(3.0))
    (bundle / "media" / "audio" / "m1-2.m4a").write_bytes(m4a_silence(2.0))
    (bundle / "media" / "audio" / "m1-3.wav").write_bytes(wav_silence(1.5))

    def use_them(manifest):
        manifest["scene"]["image"] = "media/scene.jpg"
        for order, name in [(1, "m1-1.mp3"), (2, "m1-2.m4a"), (3, "m1-3.wav")]:
            manifest["monologues"][0]["utterances"][order - 1]["audio"] = f"media/audio/{name}"

    edit_manifest(bundle, use_them)
    study = study_import(directory=bundle)
    assert (study.scene.width, study.scene.height) == (800, 500)
    stored = [
        u.audio.name.rsplit("/", 1)[-1] for u in study.monologues.get(slug="m1").utterances.all()
    ]
    assert stored[:3] == ["m1-1.mp3", "m1-2.m4a", "m1-3.wav"]


def test_audio_whose_duration_cannot_be_read_is_refused(bundle, settings):
    (bundle / "media" / "audio" / "m1-1.mp3").write_bytes(b"ID3 not really an mp3")
    (bundle / "media" / "audio" / "m1-2.webm").write_bytes(b"\x1aE\xdf\xa3webm")

    def use_them(manifest):
        utterances = manifest["monologues"][0]["utterances"]
        utterances[0]["audio"] = "media/audio/m1-1.mp3"
        utterances[1]["audio"] = "media/audio/m1-2.webm"

    edit_manifest(bundle, use_them)
    assert_refused(
        bundle,
        settings,
        "monologues[0].utterances[0].audio: media/audio/m1-1.mp3: the duration of this MP3 file "
        "cannot be read (the file's content is not a recording this app can read), so the survey "
        "could not tell whether a participant listened to the end",
        "monologues[0].utterances[1].audio: media/audio/m1-2.webm: the duration of this WEBM "
        "file cannot be read (the file's content is not a recording this app can read), so the "
        "survey could not tell whether a participant listened to the end",
    )


def test_webm_audio_is_imported_and_other_files_are_refused_by_their_content(bundle, settings):
    (bundle / "media" / "audio" / "m1-1.webm").write_bytes(webm_audio(1.25))
    (bundle / "media" / "audio" / "m1-2.ogg").write_bytes(wav_silence(0.5))

    def use_them(manifest):
        utterances = manifest["monologues"][0]["utterances"]
        utterances[0]["audio"] = "media/audio/m1-1.webm"
        utterances[1]["audio"] = "media/audio/m1-2.ogg"

    edit_manifest(bundle, use_them)
    assert_refused(
        bundle,
        settings,
        "monologues[0].utterances[1].audio: media/audio/m1-2.ogg: the file's content is WAV "
        "audio, not Ogg",
    )


# --- Every field is held to the database's limits before anything is written -------------


def test_fields_over_their_database_limits_are_refused_by_the_command(bundle, capsys):
    def overfill(manifest):
        manifest["study"]["title"] = "T" * 201
        manifest["study"]["description"] = "before\x00after"
        manifest["objects"][0]["label"] = "L" * 101
        manifest["objects"][1]["slug"] = "s" * 51
        manifest["objects"][2]["order"] = 10**20
        manifest["monologues"][0]["title"] = "M\x00"
        manifest["monologues"][1]["utterances"][0]["text"] = "a\x00b"
        manifest["distractors"][0]["label"] = "D" * 101

    edit_manifest(bundle, overfill)
    with pytest.raises(CommandError, match="nothing was imported"):
        call_command("study_import", str(bundle))
    err = capsys.readouterr().err.splitlines()
    for line in [
        "study.json: study: 'title': Ensure this value has at most 200 characters (it has 201).",
        "study.json: study: 'description': holds a NUL character (\\x00), which cannot be stored",
        "study.json: objects[0]: 'label': Ensure this value has at most 100 characters (it has 101).",
        "study.json: objects[1]: 'slug': Ensure this value has at most 50 characters (it has 51).",
        "study.json: monologues[0]: 'title': holds a NUL character (\\x00), which cannot be stored",
        "study.json: monologues[1].utterances[0]: 'text': holds a NUL character (\\x00), which "
        "cannot be stored",
        "study.json: distractors[0]: 'label': Ensure this value has at most 100 characters "
        "(it has 101).",
    ]:
        assert line in err, err
    assert any(
        line.startswith("study.json: objects[2]: 'order': Ensure this value is less than")
        for line in err
    )
    assert not Study.objects.exists()


def test_slug_with_a_trailing_newline_is_refused(bundle, settings):
    with pytest.raises(BundleError, match=r"slug 'copy\\n' may hold only a-z"):
        study_import(directory=bundle, slug="copy\n")
    assert not Study.objects.exists()


def test_deeply_nested_manifest_is_refused(bundle, settings):
    (bundle / "study.json").write_text(
        '{"schema": "givenness.study/1", "x": ' + "[" * 100000 + "]" * 100000 + "}"
    )
    assert_refused(bundle, settings, "study.json: The JSON is nested more than 16 levels deep.")


def _set(*path, value=None, delete=False):
    """Return a change of the manifest that sets (or deletes) the value at path."""

    def change(manifest):
        target = manifest
        for step in path[:-1]:
            target = target[step]
        if delete:
            del target[path[-1]]
        else:
            target[path[-1]] = value

    return change


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_set("schema", delete=True), "schema: expected 'givenness.study/1', found None"),
        (_set("study", value=5), "study: must be an object"),
        (_set("study", value=5), "study: 'title' is missing"),
        (_set("study", "title", value=5), "study: 'title' must be a string, not int"),
        (_set("study", "title", value=None), "study: 'title' is missing"),
        (_set("study", "title", value=" "), "study: 'title' must not be empty"),
        (_set("study", "description", value=[]), "study: 'description' must be a string, not list"),
        (_set("study", "slug", value="Tube"), "study: slug 'Tube' may hold only a-z, 0-9"),
        (_set("scene", delete=True), "scene: must be an object with an 'image'"),
        (_set("scene", "image", delete=True), "scene.image: a file path is required, not None"),
        (_set("objects", value={}), "objects: must be a list of objects"),
        (_set("objects", 0, "order", value=0), "objects[0]: 'order' must be a positive integer, not 0"),
        (_set("objects", 0, "order", value=2.0), "objects[0]: 'order' must be a positive integer, not 2.0"),
        (_set("objects", 0, "order", value=True), "objects[0]: 'order' must be a positive integer, not True"),
        (_set("objects", 0, "order", delete=True), "objects[0]: 'order' must be a positive integer, not None"),
        (_set("objects", 0, "aliases", value=[1]), "objects[0]: 'aliases' must be a list of strings"),
        (_set("objects", 0, "aliases", value=["a,b"]), "objects[0]: an alias must not hold a comma"),
        (_set("hotspots", value=[]), "hotspots: must be an object mapping object slugs to polygons"),
        (_set("monologues", 0, "utterances", value=[]), "monologues[0]: 'utterances' must be a non-empty list"),
        (_set("monologues", 0, "utterances", 0, value=5), "monologues[0].utterances[0]: must be an object"),
        (
            _set("monologues", 0, "utterances", 0, "probe_points", value=[1.5]),
            "monologues[0].utterances[0]: 'probe_points' must be a list of character offsets",
        ),
        (
            _set("monologues", 0, "utterances", 0, "audio", value=5),
            "monologues[0].utterances[0].audio: a file path is required, not 5",
        ),
        (_set("monologues", 0, "recording", value=[1]), "monologues[0].recording: a file path is required"),
        (_set("distractors", 0, "image", value=""), "distractors[0]: a file path is required, not ''"),
        (_set("lexicon", value={}), "lexicon: must be a list of {word, pronunciation}"),
        (_set("lexicon", value=[5]), "lexicon[0]: must be an object"),
    ],
)  # fmt: skip
def test_a_manifest_of_the_wrong_shape_is_refused_with_where_and_why(
    bundle, settings, change, message
):
    edit_manifest(bundle, change)
    assert_refused(bundle, settings, f"study.json: {message}")


def test_a_slug_given_on_import_is_checked_instead_of_the_manifests(bundle, settings):
    edit_manifest(bundle, lambda m: m["study"].update({"slug": "Not A Slug"}))
    with pytest.raises(BundleError) as error:
        study_import(directory=bundle, slug="Copy")
    assert error.value.problems == [
        "study.json: --slug: slug 'Copy' may hold only a-z, 0-9, '-' and '_'"
    ]
    assert study_import(directory=bundle, slug="copy").slug == "copy"
