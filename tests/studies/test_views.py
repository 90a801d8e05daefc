"""The staff home page and the admin's hotspot preview, per role."""

from pathlib import Path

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


def test_utterance_audio_and_recordings_are_for_the_signed_in_only(client, demo_study, annotator):
    """A participant (never signed in) gets no whole utterance nor recording by its name."""
    from tests.studies.timed import timed_recording

    monologue = demo_study.monologues.first()
    recording = timed_recording(monologue)
    audio = monologue.utterances.first().audio
    for url in (audio.url, recording.file.url):
        assert client.get(url).status_code == 404
    client.force_login(annotator)
    for url in (audio.url, recording.file.url):
        assert client.get(url).status_code == 200


def test_media_are_served_inert(client, demo_study, researcher):
    """Every medium: its own type, no sniffing, and a sandbox that runs no script."""
    audio = demo_study.monologues.first().utterances.first().audio
    client.force_login(researcher)
    for url, content_type in [
        (demo_study.scene.image.url, "image/svg+xml"),
        (audio.url, "audio/ogg"),
    ]:
        response = client.get(url)
        assert response.status_code == 200
        assert response["Content-Type"] == content_type
        assert response["X-Content-Type-Options"] == "nosniff"
        policy = response["Content-Security-Policy"]
        assert policy.startswith("sandbox;") and "default-src 'none'" in policy
        assert "script-src" not in policy
        assert response["Content-Disposition"].startswith("inline")


def test_media_of_another_type_are_downloads(client, settings):
    """A file stored before uploads were checked (an .html "image") is never shown as a page."""
    folder = Path(settings.MEDIA_ROOT) / "studies" / "old" / "distractors"
    folder.mkdir(parents=True)
    (folder / "x.html").write_text("<script>alert(document.cookie)</script>")
    response = client.get(f"{settings.MEDIA_URL}studies/old/distractors/x.html")
    assert response.status_code == 200
    assert response["Content-Type"] == "application/octet-stream"
    assert response["Content-Disposition"] == 'attachment; filename="x.html"'
    assert response["X-Content-Type-Options"] == "nosniff"
    assert response["Content-Security-Policy"].startswith("sandbox;")


def test_media_are_served_in_byte_ranges(client, demo_study, researcher):
    """A player seeking, or Safari starting, gets the part it asks for; one it cannot get, 416."""
    audio = demo_study.monologues.first().utterances.first().audio
    whole = audio.read()
    audio.close()
    client.force_login(researcher)
    full = client.get(audio.url)
    assert full["Accept-Ranges"] == "bytes"
    for header, first, last in [
        ("bytes=0-1", 0, 1),
        ("bytes=10-", 10, len(whole) - 1),
        ("bytes=-5", len(whole) - 5, len(whole) - 1),
        (f"bytes=3-{len(whole) + 100}", 3, len(whole) - 1),
    ]:
        response = client.get(audio.url, headers={"Range": header})
        assert response.status_code == 206, header
        assert b"".join(response.streaming_content) == whole[first : last + 1]
        assert response["Content-Range"] == f"bytes {first}-{last}/{len(whole)}"
        assert response["Content-Length"] == str(last - first + 1)
        assert response["Content-Type"] == "audio/ogg"
        assert response["Content-Security-Policy"].startswith("sandbox;")
    for header in ("bytes=0-1,5-9", "items=0-1", "bytes=9-3"):
        response = client.get(audio.url, headers={"Range": header})
        assert response.status_code == 200, header  # answered whole, as RFC 9110 allows
    response = client.get(audio.url, headers={"Range": f"bytes={len(whole)}-"})
    assert response.status_code == 416
    assert response["Content-Range"] == f"bytes */{len(whole)}"


@pytest.mark.parametrize(
    "path", ["../../etc/passwd", "/etc/passwd", "%2e%2e/%2e%2e/etc/passwd", "..%2f..%2fetc/passwd"]
)
def test_media_paths_cannot_leave_media_root(client, settings, tmp_path, path):
    (Path(settings.MEDIA_ROOT).parent / "outside.txt").write_text("secret")
    for candidate in (path, path.replace("etc/passwd", "outside.txt")):
        response = client.get(f"{settings.MEDIA_URL}{candidate}")
        assert response.status_code in (400, 404), candidate
        body = b"".join(response.streaming_content) if response.streaming else response.content
        assert b"secret" not in body and b"root:" not in body


def test_uploads_waiting_for_an_import_are_never_served(client, settings):
    folder = Path(settings.MEDIA_ROOT) / "imports" / "0123456789abcdef"
    folder.mkdir(parents=True)
    (folder / "responses.csv").write_text("participant,monologue\n")
    response = client.get(f"{settings.MEDIA_URL}imports/0123456789abcdef/responses.csv")
    assert response.status_code == 404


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


def _upload(name: str, data: bytes, content_type: str):
    from django.core.files.uploadedfile import SimpleUploadedFile

    return SimpleUploadedFile(name, data, content_type)


def test_admin_refuses_a_scene_svg_with_script(client, researcher):
    from studies.models import Scene
    from tests.factories import StudyFactory

    study = StudyFactory()
    client.force_login(researcher)
    svg = b'<svg xmlns="http://www.w3.org/2000/svg" width="9" height="9"><script>x()</script></svg>'
    response = client.post(
        reverse("admin:studies_scene_add"),
        {"study": study.pk, "image": _upload("s.svg", svg, "image/svg+xml")},
    )
    assert response.status_code == 200
    assert "s.svg: the SVG holds a &lt;script&gt; element" in response.content.decode()
    assert not Scene.objects.exists()


def test_admin_accepts_a_jpeg_scene(client, researcher):
    from studies.models import Scene
    from tests.factories import StudyFactory
    from tests.media import raster

    study = StudyFactory()
    client.force_login(researcher)
    response = client.post(
        reverse("admin:studies_scene_add"),
        {"study": study.pk, "image": _upload("photo.jpg", raster(64, 48, "JPEG"), "image/jpeg")},
    )
    assert response.status_code == 302, response.content.decode()[:2000]
    assert (Scene.objects.get().width, Scene.objects.get().height) == (64, 48)


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("page.html", b"<script>alert(1)</script>", "page.html: an image must be one of"),
        ("fake.png", b"<html></html>", "fake.png: the file&#x27;s content is not a PNG image"),
    ],
)
def test_admin_refuses_a_distractor_that_is_not_an_image(client, researcher, name, data, message):
    from studies.models import DistractorScene
    from tests.factories import StudyFactory

    study = StudyFactory()
    client.force_login(researcher)
    response = client.post(
        reverse("admin:studies_distractorscene_add"),
        {"study": study.pk, "label": "x", "order": 1, "image": _upload(name, data, "image/png")},
    )
    assert response.status_code == 200
    assert message in response.content.decode()
    assert not DistractorScene.objects.exists()


def test_admin_checks_utterance_audio(client, researcher):
    """Audio whose duration cannot be read is refused at upload; an MP3 is accepted."""
    from studies.models import Utterance
    from tests.factories import MonologueFactory
    from tests.media import mp3_silence

    monologue = MonologueFactory()
    client.force_login(researcher)
    url = reverse("admin:studies_monologue_change", args=[monologue.pk])

    def post(name: str, data: bytes):
        return client.post(
            url,
            {
                "study": monologue.study.pk,
                "slug": monologue.slug,
                "title": monologue.title,
                "description": "",
                "order": monologue.order,
                "utterances-TOTAL_FORMS": 1,
                "utterances-INITIAL_FORMS": 0,
                "utterances-0-order": 1,
                "utterances-0-text": "Take the tube.",
                "utterances-0-audio": _upload(name, data, "audio/mpeg"),
            },
        )

    response = post("u1.mp3", b"ID3 not an mp3")
    assert response.status_code == 200
    assert "u1.mp3: the duration of this MP3 file cannot be read" in response.content.decode()
    assert not Utterance.objects.exists()
    response = post("u1.webm", b"\x1aE\xdf\xa3")
    assert response.status_code == 200
    assert "u1.webm: the duration of this WEBM file cannot be read" in response.content.decode()
    assert not Utterance.objects.exists()
    response = post("u1.mp3", mp3_silence(1.2))
    assert response.status_code == 302, response.content.decode()[:3000]
    assert Utterance.objects.get().audio.name.endswith(".mp3")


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
    assert "s.svg: not a well-formed SVG" in response.content.decode()
    assert not Scene.objects.exists()


def test_researchers_hold_every_permission_of_the_project_apps(researcher):
    from django.contrib.auth.models import Permission

    from core.roles import RESEARCHER_APPS

    expected = {
        f"{p.content_type.app_label}.{p.codename}"
        for p in Permission.objects.filter(content_type__app_label__in=RESEARCHER_APPS)
    }
    assert {"modeling.view_modelrun", "studies.change_study", "authtoken.add_token"} <= expected
    assert expected <= researcher.get_all_permissions()
