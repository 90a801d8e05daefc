"""A large bundle upload is stored, queued and imported by a worker; a bad one keeps its problems."""

from datetime import timedelta
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse
from django.utils import timezone

from studies.computations import STALLED_AFTER
from studies.import_jobs import UPLOAD_FOLDER
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.models import ImportJob, Study
from tests.studies.test_study_pages import bad_bundle, zipped
from tests.worker import queue_worker

pytestmark = pytest.mark.django_db


def upload(client, data: bytes, slug: str = ""):
    bundle = SimpleUploadedFile("../../bundle.zip", data, content_type="application/zip")
    return client.post(reverse("study-bundle-import"), {"bundle": bundle, "slug": slug})


def stored_files(settings) -> list[Path]:
    """Return the uploads kept in the media storage for the import jobs."""
    root = Path(settings.MEDIA_ROOT) / UPLOAD_FOLDER
    return sorted(p for p in root.rglob("*") if p.is_file()) if root.exists() else []


def test_a_large_bundle_is_queued_and_the_worker_imports_it(
    rclient, researcher, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 1000
    response = upload(rclient, zipped(DEMO_BUNDLE), slug="tube-later")

    job = ImportJob.objects.get()
    assert response.status_code == 302 and response["Location"] == job.get_absolute_url()
    assert (job.kind, job.status, job.slug, job.created_by) == (
        "bundle",
        "queued",
        "tube-later",
        researcher,
    )
    assert [p.name for p in stored_files(settings)] == ["bundle.zip"]
    assert not Study.objects.filter(slug="tube-later").exists()
    page = rclient.get(job.get_absolute_url()).content.decode()
    assert "Study bundle" in page and 'id="background-progress"' in page

    queue_worker().run()

    job.refresh_from_db()
    study = Study.objects.get(slug="tube-later")
    assert (job.status, job.study, job.result_url) == ("finished", study, "/studies/tube-later/")
    assert (job.progress_done, job.progress_total, job.uploads) == (1, 1, {})
    assert stored_files(settings) == []
    assert study.scene_objects.count() == 8


def test_a_large_bad_bundle_fails_with_every_problem_and_writes_no_study(
    rclient, tmp_path, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 1000
    studies = Study.objects.count()

    upload(rclient, bad_bundle(tmp_path))
    queue_worker().run()

    job = ImportJob.objects.get()
    assert job.status == "failed" and job.study is None and job.uploads == {}
    assert len(job.problems) == 2
    assert "'red' is not a colour of the form #rrggbb" in job.problems[0]
    assert "'media/missing.mp3' is missing from the bundle" in job.problems[1]
    assert Study.objects.count() == studies and stored_files(settings) == []
    page = rclient.get(job.get_absolute_url()).content.decode()
    assert "2 problems; nothing was imported" in page
    assert f'href="{reverse("study-bundle-import")}"' in page


def test_a_small_bundle_is_still_imported_in_the_request(rclient, settings, database_tasks):
    settings.BACKGROUND_IMPORT_BYTES = 10**9
    response = upload(rclient, zipped(DEMO_BUNDLE))
    assert response.status_code == 302 and response["Location"] == "/studies/ofai-tube/"
    assert not ImportJob.objects.exists()


def test_an_import_left_running_by_a_killed_worker_fails_at_the_next_upload(
    rclient, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 1000
    upload(rclient, zipped(DEMO_BUNDLE), slug="tube-killed")
    silent = timezone.now() - STALLED_AFTER - timedelta(seconds=1)
    ImportJob.objects.update(status="running", progress_at=silent)
    busy = ImportJob.objects.get()

    upload(rclient, zipped(DEMO_BUNDLE), slug="tube-again")

    busy.refresh_from_db()
    assert (busy.status, busy.uploads) == ("failed", {})
    assert busy.problems == [
        "The import was left unfinished: its worker stopped while computing it. "
        "Upload it again to retry."
    ]
    again = ImportJob.objects.exclude(pk=busy.pk).get()
    assert again.status == "queued"
    assert [p.parent.name for p in stored_files(settings)] == [
        Path(again.uploads["bundle.zip"]).parent.name
    ]
