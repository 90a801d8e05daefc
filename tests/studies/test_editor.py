"""The scene and objects pages, the object services and the hotspot save endpoint."""

import html
import json

import pytest
from django.core.exceptions import ValidationError
from django.core.files.uploadedfile import SimpleUploadedFile
from django.db import connection
from django.test import Client
from django.test.utils import CaptureQueriesContext
from django.urls import reverse
from django.utils import timezone

from studies import objects as object_services
from studies import protection
from studies.models import Scene, SceneObject, StudyChange
from studies.palette import OBJECT_COLOURS, colour_next
from studies.protection import MaterialProtected
from tests.factories import (
    SQUARE,
    SVG,
    AnnotatorFactory,
    ResearcherFactory,
    SceneFactory,
    SceneObjectFactory,
    StudyFactory,
)
from tests.media import raster

pytestmark = pytest.mark.django_db

TRIANGLE = [[0.5, 0.1], [0.9, 0.9], [0.1, 0.9]]


@pytest.fixture
def researcher_client(client):
    client.force_login(ResearcherFactory())
    return client


@pytest.fixture
def refuse_everything():
    """Register a guard that refuses every change, as one with answers or mentions would."""

    def guard(*, study, change, target):
        return [f"{change} refused: {target.slug} has answers. Duplicate the study."]

    protection.register_guard(guard)
    yield
    protection._guards.remove(guard)


def polygon_url(obj):
    return reverse("study-object-polygon", args=[obj.study.slug, obj.pk])


def post_polygon(client, obj, polygon):
    return client.post(polygon_url(obj), {"polygon": polygon}, content_type="application/json")


# Services


def test_create_appends_in_order_and_records_the_change(study, researcher):
    first = object_services.object_create(study=study, user=researcher, slug="cup", label="Cup")
    second = object_services.object_create(
        study=study, user=researcher, slug="box", label="Box", polygon=SQUARE
    )
    assert (first.order, second.order) == (1, 2)
    assert first.polygon == [] and second.polygon == SQUARE
    assert list(StudyChange.objects.values_list("what", flat=True)) == [
        "object box added",
        "object cup added",
    ]


def test_objects_created_without_a_colour_get_distinct_palette_colours(study, researcher):
    SceneObjectFactory(study=study, slug="box", colour=OBJECT_COLOURS[0])
    colours = [
        object_services.object_create(study=study, user=researcher, slug=s, label=s).colour
        for s in ("cup", "lamp")
    ]
    assert colours == list(OBJECT_COLOURS[1:3])
    chosen = object_services.object_create(
        study=study, user=researcher, slug="mug", label="Mug", colour="#123456"
    )
    assert chosen.colour == "#123456"


def test_the_next_colour_is_the_first_free_one_and_cycles_once_all_are_used():
    assert colour_next(used=[]) == OBJECT_COLOURS[0]
    assert colour_next(used=[OBJECT_COLOURS[0].upper(), "#123456"]) == OBJECT_COLOURS[1]
    assert colour_next(used=[*OBJECT_COLOURS, OBJECT_COLOURS[0]]) == OBJECT_COLOURS[1]
    assert len(set(OBJECT_COLOURS)) == len(OBJECT_COLOURS) == 8


@pytest.mark.parametrize(
    ("values", "field", "message"),
    [
        ({"slug": "Big Cup"}, "slug", "lower-case letters"),
        ({"slug": ""}, "slug", "cannot be blank"),
        ({"label": ""}, "label", "cannot be blank"),
        ({"label": "x" * 101}, "label", "at most 100 characters"),
        ({"colour": "red"}, "colour", "not a colour of the form #rrggbb"),
        ({"polygon": [[0, 0], [1, 1]]}, "polygon", "at least 3 points"),
        ({"polygon": [[0, 0], [2, 1], [0, 1]]}, "polygon", "outside the image"),
    ],
)
def test_create_refuses_bad_values_and_writes_nothing(study, researcher, values, field, message):
    arguments = {"slug": "cup", "label": "Cup", "colour": "#123456", **values}
    with pytest.raises(ValidationError) as caught:
        object_services.object_create(study=study, user=researcher, **arguments)
    assert message in " ".join(caught.value.message_dict[field])
    assert not SceneObject.objects.exists()
    assert not StudyChange.objects.exists()


def test_create_refuses_a_slug_taken_in_the_study(study, researcher):
    SceneObjectFactory(study=study, slug="cup")
    with pytest.raises(ValidationError, match="already has an object 'cup'"):
        object_services.object_create(study=study, user=researcher, slug="cup", label="Cup")
    assert SceneObject.objects.count() == 1


def test_update_label_and_colour_is_recorded(study, researcher):
    obj = SceneObjectFactory(study=study, slug="cup", label="Cup")
    object_services.object_update(
        scene_object=obj, user=researcher, slug="cup", label="Mug", colour="#ff0000"
    )
    obj.refresh_from_db()
    assert (obj.label, obj.colour) == ("Mug", "#ff0000")
    assert StudyChange.objects.get().what == "object cup: label 'Mug', colour #ff0000"


def test_reslug_and_delete_are_refused_when_a_guard_says_so(study, researcher, refuse_everything):
    obj = SceneObjectFactory(study=study, slug="cup", label="Cup")
    with pytest.raises(MaterialProtected) as caught:
        object_services.object_update(
            scene_object=obj, user=researcher, slug="mug", label="Mug", colour=obj.colour
        )
    assert caught.value.problems == ["object_reslug refused: cup has answers. Duplicate the study."]
    with pytest.raises(MaterialProtected, match="object_delete refused"):
        object_services.object_delete(scene_object=obj, user=researcher)
    obj.refresh_from_db()
    assert (obj.slug, obj.label) == ("cup", "Cup")
    assert not StudyChange.objects.exists()


def test_harmless_edits_pass_a_guard(study, researcher, refuse_everything):
    obj = SceneObjectFactory(study=study, slug="cup")
    object_services.object_update(
        scene_object=obj, user=researcher, slug="cup", label="Mug", colour="#000000"
    )
    object_services.object_polygon_set(scene_object=obj, user=researcher, polygon=TRIANGLE)
    obj.refresh_from_db()
    assert obj.polygon == TRIANGLE


def test_delete_closes_the_gap_in_the_order(study, researcher):
    a, b, c = (SceneObjectFactory(study=study, order=n) for n in (1, 2, 3))
    object_services.object_delete(scene_object=b, user=researcher)
    assert list(study.scene_objects.values_list("pk", "order")) == [(a.pk, 1), (c.pk, 2)]


def test_reorder_and_move(study, researcher):
    a, b, c = (SceneObjectFactory(study=study, order=n) for n in (1, 2, 3))
    object_services.objects_reorder(study=study, user=researcher, ids=[c.pk, a.pk, b.pk])
    assert list(study.scene_objects.values_list("pk", flat=True)) == [c.pk, a.pk, b.pk]
    object_services.object_move(scene_object=b, user=researcher, step=-1)
    assert list(study.scene_objects.values_list("pk", flat=True)) == [c.pk, b.pk, a.pk]


def test_reorder_must_name_every_object_once(study, researcher):
    a, b = (SceneObjectFactory(study=study, order=n) for n in (1, 2))
    for ids in ([a.pk], [a.pk, a.pk], [a.pk, b.pk, 999]):
        with pytest.raises(ValidationError, match="every object of the study once"):
            object_services.objects_reorder(study=study, user=researcher, ids=ids)
    assert list(study.scene_objects.values_list("pk", flat=True)) == [a.pk, b.pk]


# The polygon endpoint


def test_saving_a_polygon_answers_the_object_and_the_warnings(study, researcher_client):
    obj = SceneObjectFactory(study=study, slug="cup", label="Cup")
    SceneObjectFactory(study=study, slug="box", label="Box", polygon=TRIANGLE)
    response = post_polygon(researcher_client, obj, TRIANGLE)
    assert response.status_code == 200
    body = response.json()
    assert body["object"]["polygon"] == TRIANGLE
    assert body["object"]["slug"] == "cup"
    assert body["hotspot_warnings"] == [
        "Cup and Box overlap: a click in the shared area selects only the one drawn on top."
    ]
    obj.refresh_from_db()
    assert obj.polygon == TRIANGLE
    assert StudyChange.objects.get().what == "object cup: hotspot shape"


def test_a_run_of_saves_is_one_change_in_the_log(study, researcher_client):
    cup = SceneObjectFactory(study=study, slug="cup")
    box = SceneObjectFactory(study=study, slug="box")
    post_polygon(researcher_client, cup, SQUARE)
    first = StudyChange.objects.get()
    post_polygon(researcher_client, box, SQUARE)
    post_polygon(researcher_client, cup, TRIANGLE)
    changes = list(StudyChange.objects.values_list("pk", "what"))
    assert changes == [
        (first.pk, "object cup: hotspot shape"),
        (changes[1][0], "object box: hotspot shape"),
    ]
    assert StudyChange.objects.get(pk=first.pk).at > first.at


def test_a_save_after_a_pause_or_by_someone_else_is_a_new_change(study, researcher_client, client):
    cup = SceneObjectFactory(study=study, slug="cup")
    post_polygon(researcher_client, cup, SQUARE)
    StudyChange.objects.update(at=timezone.now() - object_services.POLYGON_EDIT_MERGE)
    post_polygon(researcher_client, cup, TRIANGLE)
    client.force_login(ResearcherFactory())
    post_polygon(client, cup, SQUARE)
    post_polygon(researcher_client, cup, [])
    assert StudyChange.objects.count() == 4
    assert StudyChange.objects.first().what == "object cup: hotspot removed"


def test_a_save_reads_and_writes_in_few_statements(study, researcher_client):
    objects = [SceneObjectFactory(study=study) for _ in range(5)]
    post_polygon(researcher_client, objects[0], SQUARE)
    with CaptureQueriesContext(connection) as queries:
        assert post_polygon(researcher_client, objects[0], TRIANGLE).status_code == 200
    # Session, user, their roles, throttle read and write, the objects with the scene, then the
    # shape and the log: in one statement on PostgreSQL, two in a transaction elsewhere.
    statements = [q["sql"] for q in queries.captured_queries if "SAVEPOINT" not in q["sql"]]
    assert len(statements) == (7 if connection.vendor == "postgresql" else 8), statements


def test_a_tiny_hotspot_is_saved_with_a_warning(study, researcher_client):
    obj = SceneObjectFactory(study=study, label="Pin")
    tiny = [[0.5, 0.5], [0.52, 0.5], [0.52, 0.52]]
    body = post_polygon(researcher_client, obj, tiny).json()
    assert body["hotspot_warnings"][0].startswith("Pin is 8 x 6 px on a 390 px wide phone")


def test_an_empty_polygon_removes_the_hotspot(study, researcher_client):
    obj = SceneObjectFactory(study=study)
    assert post_polygon(researcher_client, obj, []).status_code == 200
    obj.refresh_from_db()
    assert obj.polygon == []


@pytest.mark.parametrize(
    ("polygon", "message"),
    [
        ([[0.1, 0.1], [0.2, 0.2]], "the polygon needs at least 3 points, it has 2"),
        ([[0.1, 0.1], [1.2, 0.2], [0.1, 0.3]], "point 2 [1.2, 0.2] lies outside the image"),
        ([[0.1, 0.1], "x", [0.1, 0.3]], "point 2 must be a pair of numbers"),
        ([[0.1, 0.1], [True, 0.2], [0.1, 0.3]], "point 2 must be a pair of numbers"),
        ({"x": 1}, "the polygon must be a list of [x, y] points"),
        ([[0.5, 0.5]] * 501, "at most 500 points"),
    ],
)
def test_a_bad_polygon_is_refused_and_nothing_written(study, researcher_client, polygon, message):
    obj = SceneObjectFactory(study=study)
    response = post_polygon(researcher_client, obj, polygon)
    assert response.status_code == 400
    assert message in json.dumps(response.json())
    obj.refresh_from_db()
    assert obj.polygon == SQUARE
    assert not StudyChange.objects.exists()


def test_a_body_without_polygon_or_not_json_is_refused(study, researcher_client):
    obj = SceneObjectFactory(study=study)
    assert researcher_client.post(polygon_url(obj), {}, content_type="application/json").json() == {
        "polygon": ["This field is required."]
    }
    response = researcher_client.post(polygon_url(obj), "{", content_type="application/json")
    assert response.status_code == 400
    obj.refresh_from_db()
    assert obj.polygon == SQUARE


def test_an_object_of_another_study_is_not_found(study, researcher_client):
    other = SceneObjectFactory()
    url = reverse("study-object-polygon", args=[study.slug, other.pk])
    response = researcher_client.post(url, {"polygon": TRIANGLE}, content_type="application/json")
    assert response.status_code == 404


@pytest.mark.parametrize("who", ["anonymous", "annotator"])
def test_only_researchers_save_polygons(study, client, who):
    obj = SceneObjectFactory(study=study)
    if who == "annotator":
        client.force_login(AnnotatorFactory())
    assert post_polygon(client, obj, TRIANGLE).status_code == 403
    obj.refresh_from_db()
    assert obj.polygon == SQUARE


def test_the_endpoint_checks_csrf(study):
    from django.test import Client

    client = Client(enforce_csrf_checks=True)
    client.force_login(ResearcherFactory())
    obj = SceneObjectFactory(study=study)
    response = post_polygon(client, obj, TRIANGLE)
    assert response.status_code == 403
    assert "CSRF" in response.json()["detail"]


# The objects page


def test_objects_page_hands_the_editor_its_data(study, researcher_client):
    obj = SceneObjectFactory(study=study, slug="cup")
    response = researcher_client.get(reverse("study-objects", args=[study.slug]))
    assert response.status_code == 200
    data = response.context["editor"]
    assert data["width"] == 400 and data["objects"][0]["slug"] == "cup"
    assert data["objects"][0]["url"] == polygon_url(obj)
    assert b'data-testid="select-object-cup"' in response.content
    assert b"hotspot-editor.js" in response.content
    # The add form offers the next colour of the palette, not the one the cup has.
    assert response.context["new_colour"] == colour_next(used=[obj.colour])


def test_objects_page_without_a_scene_links_to_the_upload(researcher_client):
    study = StudyFactory()
    response = researcher_client.get(reverse("study-objects", args=[study.slug]))
    assert b"Upload the scene" in response.content
    assert b"hotspot-editor.js" not in response.content


def test_objects_page_adds_edits_moves_and_deletes(study, researcher_client):
    url = reverse("study-objects", args=[study.slug])
    response = researcher_client.post(url, {"action": "create", "slug": "cup", "label": "Cup"})
    assert response.status_code == 302
    cup = SceneObject.objects.get(slug="cup")
    box = object_services.object_create(study=study, user=None, slug="box", label="Box")
    researcher_client.post(
        url,
        {"action": "update", "object": cup.pk, "slug": "mug", "label": "Mug", "colour": "#000000"},
    )
    cup.refresh_from_db()
    assert (cup.slug, cup.label, cup.colour) == ("mug", "Mug", "#000000")
    researcher_client.post(url, {"action": "down", "object": cup.pk})
    assert list(study.scene_objects.values_list("slug", flat=True)) == ["box", "mug"]
    researcher_client.post(url, {"action": "delete", "object": box.pk})
    assert list(study.scene_objects.values_list("slug", flat=True)) == ["mug"]


def test_objects_page_shows_problems_and_writes_nothing(study, researcher_client):
    url = reverse("study-objects", args=[study.slug])
    response = researcher_client.post(url, {"action": "create", "slug": "Bad Slug", "label": ""})
    assert response.status_code == 400
    assert "slug: use lower-case letters" in response.content.decode()
    assert "label: This field cannot be blank." in response.content.decode()
    assert not SceneObject.objects.exists()
    response = researcher_client.post(url, {"action": "delete", "object": "999999999999999999999"})
    assert response.status_code == 400
    assert "no such object" in response.content.decode()


def test_objects_page_shows_a_protection_refusal(study, researcher_client, refuse_everything):
    obj = SceneObjectFactory(study=study, slug="cup")
    url = reverse("study-objects", args=[study.slug])
    response = researcher_client.post(url, {"action": "delete", "object": obj.pk})
    assert response.status_code == 400
    assert (
        "object_delete refused: cup has answers. Duplicate the study." in response.content.decode()
    )
    assert SceneObject.objects.filter(pk=obj.pk).exists()


def test_the_add_endpoint_answers_the_new_row_and_the_next_colour(study, researcher_client):
    SceneObjectFactory(study=study, slug="box", colour=OBJECT_COLOURS[0], order=1)
    url = reverse("study-object-add", args=[study.slug])
    response = researcher_client.post(url, {"slug": "cup", "label": "Cup", "aliases": "a ,b"})
    assert response.status_code == 201
    body = response.json()
    cup = SceneObject.objects.get(slug="cup")
    assert (cup.colour, cup.aliases, cup.order) == (OBJECT_COLOURS[1], "a, b", 2)
    assert body["ok"] and body["message"] == "Object cup added: select it and draw its hotspot."
    assert body["object"] == {
        "id": cup.pk,
        "slug": "cup",
        "label": "Cup",
        "colour": OBJECT_COLOURS[1],
        "polygon": [],
        "url": polygon_url(cup),
    }
    assert body["colour"] == OBJECT_COLOURS[2]
    row = body["row"]
    assert 'data-testid="object-cup"' in row and 'data-testid="select-object-cup"' in row
    assert 'name="csrfmiddlewaretoken"' in row
    # The cup is last, not first: it moves up, not down.
    assert 'aria-label="Move Cup up" >' in row and 'aria-label="Move Cup down" disabled' in row
    assert StudyChange.objects.get().what == "object cup added"


def test_the_add_endpoint_refuses_bad_values_as_the_page_does_and_writes_nothing(
    study, researcher_client
):
    SceneObjectFactory(study=study, slug="cup")
    url = reverse("study-object-add", args=[study.slug])
    response = researcher_client.post(url, {"slug": "Bad Slug", "label": ""})
    assert response.status_code == 400
    problems = response.json()["problems"]
    assert "label: This field cannot be blank." in problems
    assert any(p.startswith("slug: use lower-case letters") for p in problems)
    response = researcher_client.post(url, {"slug": "cup", "label": "Cup"})
    assert response.json()["problems"] == ["slug: the study already has an object 'cup'"]
    assert SceneObject.objects.count() == 1 and not StudyChange.objects.exists()
    assert researcher_client.get(url).status_code == 405


def test_the_add_endpoint_checks_csrf(study):
    from django.test import Client

    client = Client(enforce_csrf_checks=True)
    client.force_login(ResearcherFactory())
    url = reverse("study-object-add", args=[study.slug])
    assert client.post(url, {"slug": "cup", "label": "Cup"}).status_code == 403
    assert not SceneObject.objects.exists()


# The scene page


def upload(name, data):
    return SimpleUploadedFile(name, data)


def test_first_upload_is_stored_with_its_size():
    from django.test import Client

    client = Client()
    client.force_login(ResearcherFactory())
    study = StudyFactory()
    url = reverse("study-scene", args=[study.slug])
    response = client.post(url, {"image": upload("room.jpg", raster(640, 480, "JPEG"))})
    assert response.status_code == 302
    scene = Scene.objects.get(study=study)
    assert (scene.width, scene.height) == (640, 480)
    assert scene.image.name.startswith(f"studies/{study.slug}/room")
    assert scene.image.storage.exists(scene.image.name)


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("room.gif", b"GIF89a", "an image must be one of .jpeg, .jpg, .png, .svg"),
        ("room.png", b"not a png", "the file's content is not a PNG image"),
        ("room.svg", b"<svg><script/></svg>", "lacks xmlns"),
        (
            "room.svg",
            b'<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"><script/></svg>',
            "holds a <script> element",
        ),
    ],
)
def test_a_bad_upload_is_refused_and_nothing_written(researcher_client, name, data, message):
    study = StudyFactory()
    response = researcher_client.post(
        reverse("study-scene", args=[study.slug]), {"image": upload(name, data)}
    )
    assert response.status_code == 400
    assert message in html.unescape(response.content.decode())
    assert not Scene.objects.exists()
    assert not StudyChange.objects.exists()


def test_an_upload_without_a_file_is_refused(researcher_client):
    study = StudyFactory()
    response = researcher_client.post(reverse("study-scene", args=[study.slug]), {})
    assert response.status_code == 400
    assert "choose an SVG, PNG or JPEG file" in response.content.decode()


def test_replacing_asks_for_confirmation_then_keeps_the_hotspots(study, researcher_client):
    obj = SceneObjectFactory(study=study, polygon=TRIANGLE)
    old = Scene.objects.get(study=study)
    old_name = old.image.name
    url = reverse("study-scene", args=[study.slug])
    response = researcher_client.post(url, {"image": upload("wide.png", raster(800, 300))})
    assert response.status_code == 200
    page = response.content.decode()
    assert 'data-testid="scene-confirm"' in page
    assert "every x is multiplied by 2.000 and every y by 1.000" in page
    assert 'data-testid="aspect-warning"' in page
    # Nothing replaced yet.
    old.refresh_from_db()
    assert (old.width, old.height, old.image.name) == (400, 300, old_name)

    # Without the box ticked the confirmation is asked again.
    response = researcher_client.post(url, {"action": "confirm"})
    assert response.status_code == 400
    assert "tick the box" in response.content.decode()
    old.refresh_from_db()
    assert old.width == 400

    response = researcher_client.post(url, {"action": "confirm", "confirm": "yes"})
    assert response.status_code == 302
    scene = Scene.objects.get(study=study)
    assert (scene.width, scene.height) == (800, 300)
    assert scene.image.name != old_name
    obj.refresh_from_db()
    assert obj.polygon == TRIANGLE  # normalised: the old image is stretched onto the new
    assert StudyChange.objects.get().what.startswith("scene replaced by wide.png (800 x 300 px)")
    # The waiting upload is gone; the old file goes once the replacement is committed.
    assert "studies.scene_pending" not in researcher_client.session


def test_replacing_with_the_same_shape_does_not_warn(study, researcher_client):
    url = reverse("study-scene", args=[study.slug])
    response = researcher_client.post(
        url, {"image": upload("big.svg", SVG.replace(b"400", b"800").replace(b"300", b"600"))}
    )
    assert 'data-testid="aspect-warning"' not in response.content.decode()
    assert "multiplied by 2.000 and every y by 2.000" in response.content.decode()


def test_cancel_keeps_the_scene_and_drops_the_upload(study, researcher_client):
    from django.core.files.storage import default_storage

    url = reverse("study-scene", args=[study.slug])
    researcher_client.post(url, {"image": upload("wide.png", raster(800, 300))})
    pending = researcher_client.session["studies.scene_pending"]["name"]
    assert default_storage.exists(pending)
    researcher_client.post(url, {"action": "cancel"})
    assert not default_storage.exists(pending)
    assert Scene.objects.get(study=study).width == 400
    response = researcher_client.post(url, {"action": "confirm", "confirm": "yes"})
    assert response.status_code == 400
    assert "no upload waiting" in response.content.decode()


def pending_upload(client, study, name="wide.png") -> str:
    """Upload a replacement of the study's scene and return the stored name it waits under."""
    client.post(
        reverse("study-scene", args=[study.slug]), {"image": upload(name, raster(800, 300))}
    )
    return client.session["studies.scene_pending"]["name"]


def test_a_waiting_replacement_is_not_served_to_anyone(study, researcher_client):
    from django.core.files.storage import default_storage

    pending = pending_upload(researcher_client, study)
    assert default_storage.exists(pending)
    assert not pending.startswith(f"studies/{study.slug}/")
    for who in (Client(), researcher_client):
        response = who.get(f"/media/{pending}")
        assert response.status_code == 404, pending
        assert b"\x89PNG" not in response.content
    # Confirmed, it is the scene, served as every medium is; the waiting copy is gone.
    researcher_client.post(
        reverse("study-scene", args=[study.slug]), {"action": "confirm", "confirm": "yes"}
    )
    assert not default_storage.exists(pending)
    scene = Scene.objects.get(study=study)
    assert Client().get(scene.image.url).status_code == 200


def test_a_newer_replacement_supersedes_the_waiting_one_from_any_session(study, researcher_client):
    from django.core.files.storage import default_storage

    elsewhere = Client()
    elsewhere.force_login(ResearcherFactory())
    first = pending_upload(elsewhere, study, "first.png")
    second = pending_upload(researcher_client, study, "second.png")
    assert not default_storage.exists(first) and default_storage.exists(second)
    response = elsewhere.post(
        reverse("study-scene", args=[study.slug]), {"action": "confirm", "confirm": "yes"}
    )
    assert response.status_code == 400
    assert "no upload waiting" in response.content.decode()
    assert Scene.objects.get(study=study).width == 400


def test_replacements_abandoned_for_a_day_are_deleted_at_the_next_upload(study, researcher_client):
    import os
    import time

    from django.core.files.storage import default_storage

    from studies.scenes import PENDING_MAX_AGE

    abandoned = pending_upload(researcher_client, SceneFactory(study=StudyFactory()).study)
    waiting = pending_upload(researcher_client, SceneFactory(study=StudyFactory()).study)
    then = time.time() - PENDING_MAX_AGE.total_seconds() - 60
    os.utime(default_storage.path(abandoned), (then, then))
    kept = pending_upload(researcher_client, study)
    assert not default_storage.exists(abandoned)
    assert default_storage.exists(waiting) and default_storage.exists(kept)


def test_a_bad_replacement_changes_nothing(study, researcher_client):
    url = reverse("study-scene", args=[study.slug])
    response = researcher_client.post(url, {"image": upload("wide.png", b"junk")})
    assert response.status_code == 400
    assert "studies.scene_pending" not in researcher_client.session
    assert Scene.objects.get(study=study).width == 400


def test_the_service_refuses_an_unconfirmed_replacement(study, researcher):
    from studies.scenes import scene_set, scene_upload_check

    checked = scene_upload_check(name="x.png", data=raster(10, 10))
    with pytest.raises(ValidationError, match="Confirm the replacement"):
        scene_set(study=study, user=researcher, upload=checked)
    assert Scene.objects.get(study=study).width == 400


@pytest.mark.parametrize("name", ["study-scene", "study-objects", "study-object-add"])
def test_builder_pages_refuse_annotators_and_send_anonymous_to_log_in(client, name):
    study = StudyFactory()
    url = reverse(name, args=[study.slug])
    assert client.get(url).status_code == 302
    client.force_login(AnnotatorFactory())
    assert client.get(url).status_code == 403
    assert client.post(url, {"action": "create", "slug": "x", "label": "X"}).status_code == 403
    assert not SceneObject.objects.exists()
