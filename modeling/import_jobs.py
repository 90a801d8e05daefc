"""Importing an uploaded linguistic.csv and responses.csv: in the request, or by a worker if large."""

import tempfile
from collections.abc import Callable
from pathlib import Path

from django.contrib.auth.models import AbstractBaseUser
from django.core.files import File
from django.urls import reverse
from django_tasks import task

from modeling.imports import NamedPath, engine_data_import, engine_files_read
from modeling.services.data import LINGUISTIC_NAME, RESPONSES_NAME
from studies.import_jobs import import_is_large, import_job_execute, import_job_queue, uploads_copy
from studies.models import ImportJob, Study

STAGES = ("reading the files", "checking and storing")


def engine_upload_import(
    *,
    folder: Path,
    slug: str,
    create: bool = False,
    user: AbstractBaseUser | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> tuple[Study, int, int]:
    """Import folder's linguistic.csv and responses.csv as import_engine_data does.

    Problems name the files by these names. Returns (study, linguistic rows, participants).
    """
    report = progress or (lambda done, total, stage: None)
    report(0, len(STAGES), STAGES[0])
    linguistic, responses = engine_files_read(
        linguistic=NamedPath(folder / LINGUISTIC_NAME, LINGUISTIC_NAME),
        responses=NamedPath(folder / RESPONSES_NAME, RESPONSES_NAME),
    )
    report(1, len(STAGES), STAGES[1])
    imported = engine_data_import(
        slug=slug, linguistic=linguistic, responses=responses, create=create, user=user
    )
    report(2, len(STAGES), "imported")
    return imported


def engine_upload_submit(
    *,
    linguistic: File,
    responses: File,
    slug: str,
    create: bool = False,
    user: AbstractBaseUser | None = None,
) -> ImportJob | tuple[Study, int, int]:
    """Import the uploaded pair now, or queue it for a worker when it is large; return which.

    Large is over BACKGROUND_IMPORT_BYTES together. Now: returns engine_upload_import's
    answer, or raises ModelingError with every problem. Queued: returns the job.
    """
    uploads = {LINGUISTIC_NAME: linguistic, RESPONSES_NAME: responses}
    if import_is_large(linguistic, responses):
        return import_job_queue(
            kind=ImportJob.Kind.ENGINE_DATA,
            uploads=uploads,
            task=engine_data_import_task,
            user=user,
            slug=slug,
            create=create,
        )
    with tempfile.TemporaryDirectory(prefix="givenness-import-") as temporary:
        folder = Path(temporary)
        uploads_copy(uploads, folder)
        return engine_upload_import(folder=folder, slug=slug, create=create, user=user)


def _engine_work(
    job: ImportJob, folder: Path, progress: Callable[[int, int, str], None]
) -> tuple[Study, str]:
    study, _, _ = engine_upload_import(
        folder=folder, slug=job.slug, create=job.create, user=job.created_by, progress=progress
    )
    return study, reverse("modeling:study", args=[study.slug])


@task()
def engine_data_import_task(job_id: int) -> str:
    """Import queued engine data job job_id in a worker; return the status it ends in."""
    return import_job_execute(job_id=job_id, work=_engine_work).status
