"""The staff home page and the admin's hotspot preview, per role."""

import pytest
from django.urls import reverse

from tests.factories import UserFactory

pytestmark = pytest.mark.django_db


def test_anonymous_is_sent_to_login(client):
    response = client.get(reverse("home"))
    assert response.status_code == 302
    assert response["Location"].startswith(reverse("login"))


def test_researcher_sees_the_studies(client, researcher, demo_study):
    client.force_login(researcher)
    response = client.get(reverse("home"))
    assert response.status_code == 200
    assert b"OFAI tube task" in response.content
    assert b"8 objects" in response.content and b"4 monologues" in response.content
    assert reverse("admin:studies_study_change", args=[demo_study.pk]).encode() in response.content


def test_annotator_sees_no_admin_link(client, annotator, demo_study):
    client.force_login(annotator)
    response = client.get(reverse("home"))
    assert response.status_code == 200
    assert reverse("admin:studies_study_change", args=[demo_study.pk]).encode() not in (
        response.content
    )


def test_user_without_role_is_told(client):
    client.force_login(UserFactory())
    assert b"Your account has no role yet" in client.get(reverse("home")).content


def test_login_page_renders(client):
    response = client.get(reverse("login"))
    assert response.status_code == 200
    assert b'name="csrfmiddlewaretoken"' in response.content


def test_admin_draws_the_scene_with_its_hotspots(client, researcher, demo_study):
    client.force_login(researcher)
    response = client.get(reverse("admin:studies_study_change", args=[demo_study.pk]))
    assert response.status_code == 200
    content = response.content.decode()
    assert 'class="hotspot-preview"' in content
    assert content.count("<polygon") == 8
    assert "<title>Yellow-green connection</title>" in content
    assert demo_study.scene.image.url in content


def test_annotator_cannot_open_the_admin(client, annotator, demo_study):
    client.force_login(annotator)
    response = client.get(reverse("admin:studies_study_change", args=[demo_study.pk]))
    assert response.status_code == 302


def test_media_files_are_served_by_the_app(client, demo_study):
    response = client.get(demo_study.scene.image.url)
    assert response.status_code == 200
    assert b"<svg" in b"".join(response.streaming_content)


def test_admin_reads_the_size_of_an_uploaded_scene(client, researcher):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from studies.models import Scene
    from tests.factories import StudyFactory

    study = StudyFactory()
    client.force_login(researcher)
    svg = b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 640 360"></svg>'
    response = client.post(
        reverse("admin:studies_scene_add"),
        {"study": study.pk, "image": SimpleUploadedFile("s.svg", svg, "image/svg+xml")},
    )
    assert response.status_code == 302, response.content.decode()[:2000]
    scene = Scene.objects.get(study=study)
    assert (scene.width, scene.height) == (640, 360)


def test_admin_refuses_an_unreadable_scene(client, researcher):
    from django.core.files.uploadedfile import SimpleUploadedFile

    from studies.models import Scene
    from tests.factories import StudyFactory

    study = StudyFactory()
    client.force_login(researcher)
    response = client.post(
        reverse("admin:studies_scene_add"),
        {"study": study.pk, "image": SimpleUploadedFile("s.svg", b"not an image", "image/svg")},
    )
    assert response.status_code == 200
    assert "neither a PNG nor a well-formed SVG" in response.content.decode()
    assert not Scene.objects.exists()


def test_researchers_hold_every_permission_of_the_project_apps(researcher):
    from django.contrib.auth.models import Permission

    from studies.roles import RESEARCHER_APPS

    expected = {
        f"{p.content_type.app_label}.{p.codename}"
        for p in Permission.objects.filter(content_type__app_label__in=RESEARCHER_APPS)
    }
    assert {"modeling.view_modelrun", "studies.change_study", "authtoken.add_token"} <= expected
    assert expected <= researcher.get_all_permissions()
