"""Imports from the page that a worker does: the stored upload, its job, its progress and status."""

import logging
import tempfile
import uuid
from collections.abc import Callable, Mapping
from pathlib import Path

from django.conf import settings
from django.contrib.auth.models import AbstractBaseUser, AnonymousUser
from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction
from django.urls import reverse
from django.utils import timezone
from django_tasks import task
from django_tasks.base import Task

from modeling.engine.problems import Problems
from studies.bundle_zip import study_import_zip
from studies.computations import (
    STALLED_WHY,
    computation_claim,
    computation_heartbeat,
    computation_status,
    progress_writer,
    stalled,
)
from studies.models import ImportJob, Study

# A job's kind-specific work: given the job, the folder holding its uploads under their roles'
# names and a progress callback (done, total, stage), import and return the study written and
# the page showing it; raise Problems for input that cannot be imported.
ImportWork = Callable[[ImportJob, Path, Callable[[int, int, str], None]], tuple[Study, str]]

UPLOAD_FOLDER = "imports"
CHUNK = 1024 * 1024
BUNDLE_NAME = "bundle.zip"

logger = logging.getLogger(__name__)


def import_is_large(*uploads: File) -> bool:
    """Return whether the uploads together are larger than BACKGROUND_IMPORT_BYTES."""
    return sum(upload.size for upload in uploads) > settings.BACKGROUND_IMPORT_BYTES


def background_import_mb() -> str:
    """Return BACKGROUND_IMPORT_BYTES in megabytes, as the upload pages name it."""
    return f"{settings.BACKGROUND_IMPORT_BYTES / 2**20:g}"


def uploads_copy(uploads: Mapping[str, File], folder: Path) -> None:
    """Write each upload into folder under its role's name (never the name it was sent with)."""
    for role, upload in uploads.items():
        upload.seek(0)
        with (folder / role).open("xb") as sink:
            for chunk in upload.chunks(CHUNK):
                sink.write(chunk)


@transaction.atomic
def import_jobs_stalled_fail() -> int:
    """Mark failed every import left running by a worker that is gone; drop its stored uploads."""
    jobs = list(ImportJob.objects.select_for_update().filter(stalled()))
    for job in jobs:
        _uploads_delete(job.uploads)
    return ImportJob.objects.filter(pk__in=[job.pk for job in jobs]).update(
        status=ImportJob.Status.FAILED,
        problems=[f"The import {STALLED_WHY} Upload it again to retry."],
        uploads={},
        finished_at=timezone.now(),
    )


def import_job_queue(
    *,
    kind: str,
    uploads: Mapping[str, File],
    task: Task,
    user: AbstractBaseUser | AnonymousUser | None = None,
    slug: str = "",
    create: bool = False,
) -> ImportJob:
    """Store the uploads in the media storage, record a queued job and queue task for it.

    Each upload is stored under its role's name in a folder of its own; the row and its task are
    written in one transaction, so a worker never sees one without the other.
    """
    import_jobs_stalled_fail()
    folder = f"{UPLOAD_FOLDER}/{uuid.uuid4().hex}"
    stored: dict[str, str] = {}
    try:
        for role, upload in uploads.items():
            upload.seek(0)
            stored[role] = default_storage.save(f"{folder}/{role}", upload)
        with transaction.atomic():
            job = ImportJob.objects.create(
                kind=kind,
                slug=slug,
                create=create,
                uploads=stored,
                created_by=user if user is not None and user.is_authenticated else None,
                progress_at=timezone.now(),
            )
            result = task.enqueue(job.pk)
            ImportJob.objects.filter(pk=job.pk).update(task_id=result.id)
    except BaseException:
        _uploads_delete(stored)
        raise
    job.refresh_from_db()
    return job


def _uploads_delete(stored: Mapping[str, str]) -> None:
    for name in stored.values():
        default_storage.delete(name)


def import_job_execute(*, job_id: int, work: ImportWork) -> ImportJob:
    """Run queued job job_id with work on its stored uploads, store the outcome, drop the uploads.

    A job another worker took, or one already done, is returned as it is. Input problems are
    stored as the job's problems; anything unexpected as a plain message (the traceback goes to
    the log). The stored uploads are deleted however the job ends.
    """
    claimed = computation_claim(ImportJob, job_id)
    job = ImportJob.objects.get(pk=job_id)
    if not claimed:
        return job
    try:
        with (
            computation_heartbeat(ImportJob, job_id),
            tempfile.TemporaryDirectory(prefix="givenness-import-") as temporary,
        ):
            folder = Path(temporary)
            for role, name in job.uploads.items():
                with default_storage.open(name, "rb") as stored:
                    uploads_copy({role: File(stored)}, folder)
            study, url = work(job, folder, progress_writer(ImportJob, job_id))
        fields = {"status": ImportJob.Status.FINISHED, "study": study, "result_url": url}
    except Problems as error:
        fields = {"status": ImportJob.Status.FAILED, "problems": error.problems}
    except Exception as error:
        logger.exception("Import #%s stopped with an unexpected error", job_id)
        fields = {
            "status": ImportJob.Status.FAILED,
            "problems": [
                f"The import stopped with an unexpected error ({type(error).__name__}: {error}); "
                "the server's log has the details. Nothing was imported."
            ],
        }
    finally:
        _uploads_delete(job.uploads)
    ImportJob.objects.filter(pk=job_id).update(
        **fields, uploads={}, finished_at=timezone.now(), progress_at=timezone.now()
    )
    job.refresh_from_db()
    return job


def import_job_status(*, pk: int) -> dict | None:
    """Return what the status endpoint and the job's page show of import pk, or None."""
    job = ImportJob.objects.filter(pk=pk).first()
    if job is None:
        return None
    stage, done, total = job.progress_stage, job.progress_done, job.progress_total
    status = computation_status(
        job,
        progress=f"{stage} ({done} of {total} steps done)" if total else stage,
        hint="Large imports are done by a worker beside the web server:",
        url=job.result_url or reverse("import-job", args=[job.pk]),
    )
    return status | {"problems": job.problems if job.status == ImportJob.Status.FAILED else []}


def bundle_upload_submit(
    *, upload: File, slug: str | None, user: AbstractBaseUser | None = None
) -> ImportJob | Study:
    """Import a bundle's .zip as a new study now, or queue it for a worker when it is large.

    Large is over BACKGROUND_IMPORT_BYTES. Now: returns the study or raises BundleError with
    every problem. Queued: returns the job (bundle_import_task imports it).
    """
    if not import_is_large(upload):
        return study_import_zip(upload=upload, slug=slug, owner=user)
    return import_job_queue(
        kind=ImportJob.Kind.BUNDLE,
        uploads={BUNDLE_NAME: upload},
        task=bundle_import_task,
        user=user,
        slug=slug or "",
    )


def _bundle_work(
    job: ImportJob, folder: Path, progress: Callable[[int, int, str], None]
) -> tuple[Study, str]:
    progress(0, 1, "unpacking, checking and storing")
    with (folder / BUNDLE_NAME).open("rb") as upload:
        study = study_import_zip(upload=upload, slug=job.slug or None, owner=job.created_by)
    progress(1, 1, "imported")
    return study, reverse("study-page", args=[study.slug])


@task()
def bundle_import_task(job_id: int) -> str:
    """Import queued bundle job job_id in a worker; return the status it ends in."""
    return import_job_execute(job_id=job_id, work=_bundle_work).status
