"""Study media in an S3 bucket (moto's in-process S3): upload, serving, cut prefixes, deletion."""

import json
import re
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import Client
from django.urls import reverse

from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import ProbePoint, Scene, Study
from studies.study_services import study_delete
from survey.models import Cell
from survey.services.cells import cell_rendition_ensure, cells_sync
from tests.factories import MonologueFactory, StudyFactory, UtteranceFactory
from tests.media import raster
from tests.s3 import BUCKET, bucket_keys, media_bucket
from tests.studies.timed import timed_recording
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db

OGG = (Path(DEMO_BUNDLE) / "media" / "audio" / "m1-1.ogg").read_bytes()


@pytest.fixture
def bucket(settings):
    """Keep media in a private S3 bucket, as MEDIA_STORAGE=s3 does; return the bucket's client."""
    with media_bucket(settings) as s3:
        yield s3


def keys(s3, prefix: str = "") -> set[str]:
    return bucket_keys(s3, prefix)


def body(response) -> bytes:
    return b"".join(response.streaming_content) if response.streaming else response.content


@pytest.fixture
def rclient(researcher) -> Client:
    client = Client()
    client.force_login(researcher)
    return client


def test_a_scene_and_audio_are_uploaded_to_the_bucket_and_served_by_the_app(bucket, rclient):
    study = StudyFactory(status=Study.DRAFT)
    image = raster(640, 480, "JPEG")
    response = rclient.post(
        reverse("study-scene", args=[study.slug]), {"image": SimpleUploadedFile("room.jpg", image)}
    )
    assert response.status_code == 302
    scene = Scene.objects.get(study=study)
    assert scene.image.name in keys(bucket)
    # The page's address is the app's media view, never the bucket's (which is private).
    assert scene.image.url == f"/media/{scene.image.name}"
    served = Client().get(scene.image.url)
    assert served.status_code == 200 and served["Content-Type"] == "image/jpeg"
    assert served["Content-Security-Policy"].startswith("sandbox")
    assert body(served) == image

    utterance = UtteranceFactory(
        monologue=MonologueFactory(study=study, slug="m1", order=1), order=1, text="The tube."
    )
    response = rclient.post(
        reverse("study-monologues", args=[study.slug]),
        {
            "action": "audio-upload",
            "utterance": utterance.pk,
            "audio": SimpleUploadedFile("t.ogg", OGG),
        },
    )
    assert response.status_code == 302
    utterance.refresh_from_db()
    assert utterance.audio.name in keys(bucket)
    assert body(rclient.get(utterance.audio.url)) == OGG
    # Utterance audio is for the signed-in only, from the bucket as from a folder.
    assert Client().get(utterance.audio.url).status_code == 404


def test_a_participant_hears_the_listen_steps_audio_from_the_bucket(bucket, demo_study):
    assert keys(bucket, f"studies/{demo_study.slug}/audio/")
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    walker = Walker(demo_study)
    assert walker.consent().status_code == 302
    assert walker.memorise().status_code == 302
    page = walker.client.get(walker.url("listen")).content.decode()
    participant = walker.refresh()
    found = re.search(r'<script id="survey-audio" type="application/json">(.*?)</script>', page)
    track = json.loads(found.group(1))[0]
    utterance = participant.cell.monologue.utterances.get(order=track["utterance"])
    url = track["sources"][0]["url"]
    heard = walker.client.get(url)
    assert heard.status_code == 200 and heard["Cache-Control"] == "no-store"
    assert body(heard) == bucket.get_object(Bucket=BUCKET, Key=utterance.audio.name)["Body"].read()
    # The per-participant rules hold: another participant's link is not this one's audio.
    assert Client().get(url.replace(participant.token, participant.token[::-1])).status_code == 404


def test_a_cells_cut_prefix_is_made_in_the_bucket(bucket, demo_study):
    m1 = demo_study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=len("And insert it"))
    timed_recording(m1)
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    cell = cell_rendition_ensure(cell=Cell.objects.get(study=demo_study, monologue=m1, prefix=2))
    assert cell.media.name.startswith("prefixes/")
    assert cell.media.name in keys(bucket, "prefixes/")
    head = bucket.head_object(Bucket=BUCKET, Key=cell.media.name)
    assert head["ContentLength"] > 1000


def test_a_deleted_study_takes_its_objects_from_the_bucket(
    bucket, demo_study, django_capture_on_commit_callbacks
):
    other = StudyFactory()
    kept = keys(bucket)
    owned = {name for name in kept if f"/{demo_study.slug}/" in name}
    assert owned, "the demo's media were not stored in the bucket"
    with django_capture_on_commit_callbacks(execute=True):
        deleted = study_delete(study=demo_study)
    assert deleted == len(owned)
    assert keys(bucket) == kept - owned
    assert Study.objects.filter(pk=other.pk).exists()


def test_the_admins_delete_takes_the_studys_objects_too(
    bucket, demo_study, django_capture_on_commit_callbacks
):
    from django.contrib.auth.models import User

    admin = Client()
    admin.force_login(User.objects.create_superuser("root", password=None))
    scene = demo_study.scene.image.name
    assert scene in keys(bucket)
    delete = reverse("admin:studies_study_delete", args=[demo_study.pk])
    with django_capture_on_commit_callbacks(execute=True):
        assert admin.post(delete, {"post": "yes"}).status_code == 302
    assert not Study.objects.filter(pk=demo_study.pk).exists()
    assert keys(bucket, f"studies/{demo_study.slug}/") == set()
    assert scene not in keys(bucket)


def test_the_admins_bulk_delete_takes_each_studys_objects(
    bucket, demo_study, django_capture_on_commit_callbacks
):
    from django.contrib.auth.models import User

    admin = Client()
    admin.force_login(User.objects.create_superuser("root", password=None))
    assert keys(bucket, f"studies/{demo_study.slug}/")
    changelist = reverse("admin:studies_study_changelist")
    with django_capture_on_commit_callbacks(execute=True):
        response = admin.post(
            changelist,
            {"action": "delete_selected", "_selected_action": [demo_study.pk], "post": "yes"},
        )
    assert response.status_code == 302
    assert not Study.objects.filter(pk=demo_study.pk).exists()
    assert keys(bucket, f"studies/{demo_study.slug}/") == set()
