"""Every path of study media goes through the storage API: the same flows on another backend."""

import io
import zipfile
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import Client
from django.urls import reverse

from modeling.services.runs import model_run_create
from studies.models import Scene, Study
from tests.factories import StudyFactory
from tests.media import raster

pytestmark = pytest.mark.django_db


@pytest.fixture
def memory_storage(settings):
    """Keep media in Django's in-memory storage, as a deployment keeps them in S3: not on disk."""
    settings.STORAGES = {
        **settings.STORAGES,
        "default": {"BACKEND": "django.core.files.storage.InMemoryStorage"},
    }
    yield
    files = [p for p in Path(settings.MEDIA_ROOT).rglob("*") if p.is_file()]
    assert files == [], f"written to the media folder past the storage: {files}"


@pytest.fixture
def rclient(researcher) -> Client:
    client = Client()
    client.force_login(researcher)
    return client


def body(response) -> bytes:
    return b"".join(response.streaming_content) if response.streaming else response.content


def test_a_scene_is_uploaded_stored_and_served_through_the_storage(memory_storage, rclient):
    study = StudyFactory()
    data = raster(640, 480, "JPEG")
    url = reverse("study-scene", args=[study.slug])
    response = rclient.post(url, {"image": SimpleUploadedFile("room.jpg", data)})
    assert response.status_code == 302
    scene = Scene.objects.get(study=study)
    assert type(scene.image.storage._wrapped).__name__ == "InMemoryStorage"
    assert scene.image.storage.exists(scene.image.name)
    served = Client().get(scene.image.url)
    assert served.status_code == 200 and served["Content-Type"] == "image/jpeg"
    assert body(served) == data


def test_a_bundle_is_imported_exported_duplicated_and_reported_through_the_storage(
    memory_storage, rclient, demo_study, researcher
):
    # demo_study was imported from the shipped bundle folder into the in-memory storage.
    assert type(demo_study.scene.image.storage._wrapped).__name__ == "InMemoryStorage"
    audio = demo_study.monologues.first().utterances.first().audio
    assert Client().get(audio.url).status_code == 404  # for the signed-in only
    served = rclient.get(audio.url)
    assert served.status_code == 200 and body(served) == audio.open("rb").read()

    exported = rclient.get(reverse("study-bundle-export", args=[demo_study.slug]))
    data = body(exported)
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        assert archive.read("media/scene.svg") == demo_study.scene.image.open("rb").read()
    response = rclient.post(
        reverse("study-bundle-import"),
        {"bundle": SimpleUploadedFile("b.zip", data, "application/zip"), "slug": "again"},
    )
    assert response.status_code == 302
    again = Study.objects.get(slug="again")
    assert again.scene.image.name != demo_study.scene.image.name
    assert again.scene.image.open("rb").read() == demo_study.scene.image.open("rb").read()

    response = rclient.post(
        reverse("study-duplicate", args=[demo_study.slug]), {"slug": "copy", "title": "Copy"}
    )
    assert response.status_code == 302
    copy = Study.objects.get(slug="copy")
    copied_audio = copy.monologues.first().utterances.first().audio
    assert copied_audio.name != audio.name and copied_audio.read() == audio.open("rb").read()


def test_a_report_downloads_with_its_study_media_in_another_storage(
    memory_storage, rclient, seeded_demo, researcher
):
    run = model_run_create(study=seeded_demo, user=researcher, bootstrap=20)
    response = rclient.get(reverse("modeling:download", args=[seeded_demo.slug, run.pk]))
    assert response.status_code == 200
    assert b"<svg" in body(response)
