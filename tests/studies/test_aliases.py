"""Object aliases: edited in the objects page, validated, carried by bundles."""

import json
import shutil

import pytest
from django.urls import reverse

from studies import objects as object_services
from studies.bundles import BundleError, study_export, study_import, study_to_dict
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import SceneObject, Study
from tests.factories import ResearcherFactory

pytestmark = pytest.mark.django_db


@pytest.fixture
def researcher_client(client):
    client.force_login(ResearcherFactory())
    return client


def test_aliases_are_trimmed_and_kept_comma_separated(study):
    obj = object_services.object_create(
        study=study, user=None, slug="tube", label="Tube", aliases="  the tube ,the pipe "
    )
    assert obj.aliases == "the tube, the pipe"
    object_services.object_update(
        scene_object=obj, user=None, slug="tube", label="Tube", colour=obj.colour, aliases=""
    )
    obj.refresh_from_db()
    assert obj.aliases == ""


@pytest.mark.parametrize(
    ("aliases", "message"),
    [
        ("the tube,, the pipe", "aliases: separate aliases by single commas"),
        ("the tube,", "aliases: separate aliases by single commas"),
        ("x" * 301, "aliases: Ensure this value has at most 300 characters (it has 301)."),
        ("bad\x00alias", "aliases: holds a NUL character"),
    ],
)
def test_bad_aliases_are_refused_with_the_reason_and_change_nothing(
    study, researcher_client, aliases, message
):
    obj = object_services.object_create(
        study=study, user=None, slug="tube", label="Tube", aliases="the tube"
    )
    url = reverse("study-objects", args=[study.slug])
    response = researcher_client.post(
        url,
        {
            "action": "update",
            "object": obj.pk,
            "slug": "tube",
            "label": "Tube",
            "colour": obj.colour,
            "aliases": aliases,
        },
    )
    assert response.status_code == 400
    assert message in response.content.decode()
    obj.refresh_from_db()
    assert obj.aliases == "the tube"
    response = researcher_client.post(
        url, {"action": "create", "slug": "pipe", "label": "Pipe", "aliases": aliases}
    )
    assert response.status_code == 400
    assert not SceneObject.objects.filter(slug="pipe").exists()


def test_objects_page_edits_aliases(study, researcher_client):
    url = reverse("study-objects", args=[study.slug])
    researcher_client.post(
        url, {"action": "create", "slug": "tube", "label": "Tube", "aliases": "the pipe"}
    )
    obj = SceneObject.objects.get(slug="tube")
    assert obj.aliases == "the pipe"
    response = researcher_client.get(url)
    assert 'value="the pipe"' in response.content.decode()
    researcher_client.post(
        url,
        {
            "action": "update",
            "object": obj.pk,
            "slug": "tube",
            "label": "Tube",
            "colour": obj.colour,
            "aliases": "the pipe, the hose",
        },
    )
    obj.refresh_from_db()
    assert obj.aliases == "the pipe, the hose"


@pytest.fixture
def bundle(tmp_path):
    target = tmp_path / "bundle"
    shutil.copytree(DEMO_BUNDLE, target)
    return target


def _edit(bundle, change):
    manifest = json.loads((bundle / "study.json").read_text())
    change(manifest)
    (bundle / "study.json").write_text(json.dumps(manifest))


def test_bundles_carry_aliases_and_old_bundles_import_without_them(tmp_path, bundle):
    def drop_aliases(manifest):
        for entry in manifest["objects"]:
            entry.pop("aliases", None)
        manifest["objects"][0]["aliases"] = ["the tube", "the pipe"]

    _edit(bundle, drop_aliases)
    study = study_import(directory=bundle)
    assert study.scene_objects.get(order=1).aliases == "the tube, the pipe"
    assert set(study.scene_objects.exclude(order=1).values_list("aliases", flat=True)) == {""}
    exported = tmp_path / "exported"
    study_export(study=study, directory=exported)
    original = study_to_dict(study)
    assert original["objects"][0]["aliases"] == ["the tube", "the pipe"]
    study.delete()
    assert study_to_dict(study_import(directory=exported)) == original


@pytest.mark.parametrize(
    ("aliases", "message"),
    [
        ("the tube", "study.json: objects[0]: 'aliases' must be a list of strings"),
        (["the tube, the pipe"], "study.json: objects[0]: an alias must not hold a comma"),
        (["the tube", " "], "study.json: objects[0]: aliases: separate aliases by single commas"),
        (["x" * 301], "study.json: objects[0]: aliases: Ensure this value has at most 300"),
    ],
)
def test_bad_aliases_in_a_bundle_are_reported_and_nothing_is_written(bundle, aliases, message):
    _edit(bundle, lambda m: m["objects"][0].update(aliases=aliases))
    with pytest.raises(BundleError) as error:
        study_import(directory=bundle)
    assert any(message in problem for problem in error.value.problems), error.value.problems
    assert not Study.objects.exists()


def test_a_duplicate_keeps_the_aliases_and_the_suggestion_setting(study):
    from annotator import services as annotator_services
    from annotator.selectors import annotation_settings_for
    from studies.study_services import study_duplicate

    object_services.object_create(
        study=study, user=None, slug="tube", label="Tube", aliases="the pipe"
    )
    annotator_services.annotation_settings_update(
        study=study, max_topics=2, assignment_mode="everyone", suggestions=False
    )
    copy = study_duplicate(study=study, slug="copy", title="Copy")
    assert copy.scene_objects.get(slug="tube").aliases == "the pipe"
    assert annotation_settings_for(study=copy).suggestions is False
