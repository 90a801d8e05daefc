"""The import page: a linguistic.csv and responses.csv checked as import_engine_data checks them.

Small uploads are imported in the request; large ones by a worker, on a page that follows them.
"""

from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.core.management import CommandError, call_command
from django.urls import reverse
from django_tasks_db.models import DBTaskResult

from modeling import imports
from modeling.models import ImportedStatus
from studies.models import ImportJob, Study
from survey.models import Participant
from tests.factories import AnnotatorFactory, StudyFactory
from tests.studies.test_import_jobs import stored_files
from tests.worker import queue_worker

pytestmark = pytest.mark.django_db


@pytest.fixture
def pair(engine_csvs) -> dict[str, bytes]:
    linguistic, responses = engine_csvs
    return {"linguistic": linguistic.read_bytes(), "responses": responses.read_bytes()}


def post(client, url: str, files: dict[str, bytes], **fields):
    # Hostile names: the page must never use them, neither for storing nor in its messages.
    names = {"linguistic": "../../etc/passwd", "responses": "evil.exe"}
    data = {key: SimpleUploadedFile(names[key], value) for key, value in files.items()}
    return client.post(url, {**data, **fields})


def into(study) -> str:
    return reverse("modeling:data_import", args=[study.slug])


NEW = reverse("modeling:data_study_new")


def written(study=None) -> tuple[int, int, int, int]:
    """Return what an import writes: studies, imported statuses, participants and jobs."""
    return (
        Study.objects.count(),
        ImportedStatus.objects.count(),
        Participant.objects.count(),
        ImportJob.objects.count(),
    )


def form_errors(response) -> dict[str, list[str]]:
    return {
        name: [str(e) for e in errors] for name, errors in response.context["form"].errors.items()
    }


def _work() -> int:
    """Run every queued task as a worker would, until the queue is empty; return how many ran."""
    before = DBTaskResult.objects.exclude(status="READY").count()
    queue_worker().run()
    return DBTaskResult.objects.exclude(status="READY").count() - before


# --- in the request ----------------------------------------------------------------------------


def test_a_small_pair_makes_a_new_study_in_the_request(rclient, pair):
    response = post(rclient, NEW, pair, slug="paper")
    assert response.status_code == 302
    assert response["Location"] == reverse("modeling:study", args=["paper"])
    study = Study.objects.get(slug="paper")
    assert ImportedStatus.objects.filter(utterance__monologue__study=study).count() == 4 * 4 * 8
    assert Participant.objects.filter(study=study, is_imported=True).count() == 158
    assert not ImportJob.objects.exists() and not DBTaskResult.objects.exists()
    page = rclient.get(response["Location"]).content.decode()
    assert "Created study paper: 128 linguistic statuses, 158 imported participants." in page


def test_a_small_pair_imports_into_the_study_it_matches(rclient, imported_study, pair):
    Participant.objects.filter(study=imported_study).delete()
    ImportedStatus.objects.all().delete()
    response = post(rclient, into(imported_study), pair)
    assert response.status_code == 302
    assert ImportedStatus.objects.count() == 128
    assert Participant.objects.filter(study=imported_study).count() == 158


def test_the_study_modeling_page_links_to_its_import_page(rclient, imported_study):
    page = rclient.get(reverse("modeling:study", args=[imported_study.slug])).content.decode()
    assert f'href="{into(imported_study)}"' in page
    assert f'href="{NEW}"' in rclient.get(reverse("study-bundle-import")).content.decode()


# --- validation: every bad input is refused with its message, and nothing is written -----------


def test_both_files_are_required(rclient, imported_study):
    before = written()
    response = rclient.post(into(imported_study), {})
    assert response.status_code == 400
    assert form_errors(response) == {
        "linguistic": ["This field is required."],
        "responses": ["This field is required."],
    }
    assert written() == before


def test_a_file_over_the_size_cap_is_refused(rclient, imported_study, pair, settings):
    settings.ENGINE_UPLOAD_MAX_BYTES = len(pair["linguistic"]) - 1
    before = written()
    response = post(rclient, into(imported_study), pair)
    assert response.status_code == 400
    size, limit = len(pair["linguistic"]), settings.ENGINE_UPLOAD_MAX_BYTES
    assert form_errors(response)["linguistic"] == [
        f"linguistic.csv: the file is {size:,} bytes; at most {limit:,} are accepted, "
        "nothing was imported."
    ]
    assert written() == before and stored_files(settings) == []


def test_a_file_that_is_not_utf8_text_is_refused(rclient, imported_study, pair):
    before = written()
    response = post(rclient, into(imported_study), {**pair, "responses": b"participant\n\xff\xfe"})
    assert response.status_code == 400
    assert form_errors(response) == {"responses": ["responses.csv:1: not UTF-8 text"]}
    assert written() == before


def test_a_file_holding_a_nul_byte_is_refused_with_its_line(rclient, imported_study, pair):
    before = written()
    bad = pair["linguistic"].replace(b"\n", b"\n\x00", 3).replace(b"\n\x00", b"\n", 2)
    response = post(rclient, into(imported_study), {**pair, "linguistic": bad})
    assert response.status_code == 400
    assert form_errors(response) == {"linguistic": ["linguistic.csv:4: a NUL byte; a CSV is text"]}
    assert written() == before


def test_a_new_studys_slug_is_checked_as_the_new_study_page_checks_it(
    rclient, imported_study, pair
):
    before = written()
    for slug, message in [
        ("sim", "A study with slug 'sim' already exists."),
        ("Not A Slug", "A slug may hold only a-z, 0-9 and single '-' or '_' between them."),
        ("import", "'import' names a page of the study builder; choose another slug."),
    ]:
        response = post(rclient, NEW, pair, slug=slug)
        assert response.status_code == 400
        assert form_errors(response) == {"slug": [message]}
    assert written() == before


def test_bad_data_lists_the_commands_problems_naming_the_files_and_writes_nothing(
    rclient, imported_study, pair, tmp_path, settings
):
    settings.BACKGROUND_IMPORT_BYTES = 10**9
    lines = pair["linguistic"].decode().splitlines(keepends=True)
    fields = lines[2].split(",")
    lines[2] = ",".join([*fields[:3], "0.5", "0.7", fields[5]])  # N + M + T > 1
    lines[5] = lines[5].replace(lines[5].split(",")[2], "ghost", 1)  # an object of no study
    bad = {**pair, "linguistic": "".join(lines).encode(), "responses": b"participant\n"}
    before = written()

    response = post(rclient, into(imported_study), bad)

    assert response.status_code == 400
    problems = list(response.context["problems"])
    assert problems and all(p.startswith(("linguistic.csv:", "responses.csv:")) for p in problems)
    assert "nothing was imported" in response.content.decode()
    assert written() == before and stored_files(settings) == []
    # The command says the same of the same files.
    for key, value in bad.items():
        (tmp_path / f"{key}.csv").write_bytes(value)
    with pytest.raises(CommandError) as error:
        call_command(
            "import_engine_data",
            "sim",
            linguistic=tmp_path / "linguistic.csv",
            responses=tmp_path / "responses.csv",
        )
    assert str(error.value).replace(f"{tmp_path}/", "").splitlines() == problems


def test_ids_that_do_not_match_the_study_are_listed(rclient, pair):
    other = StudyFactory(slug="other")
    before = written()
    response = post(rclient, into(other), pair)
    assert response.status_code == 400
    problems = list(response.context["problems"])
    assert problems[0].startswith("linguistic.csv:2: monologue 'm1' is not in study 'other'")
    assert written() == before


# --- in the background -------------------------------------------------------------------------


def test_a_large_pair_is_stored_queued_and_imported_by_the_worker(
    rclient, researcher, pair, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 100
    response = post(rclient, NEW, pair, slug="paper")

    job = ImportJob.objects.get()
    assert response.status_code == 302 and response["Location"] == job.get_absolute_url()
    assert (job.kind, job.status, job.slug, job.create) == ("engine_data", "queued", "paper", True)
    assert job.created_by == researcher and job.created_at is not None
    assert not Study.objects.filter(slug="paper").exists()
    # Stored through the storage API under the roles' names, never the uploads' own.
    assert sorted(p.name for p in stored_files(settings)) == ["linguistic.csv", "responses.csv"]
    assert sorted(job.uploads) == ["linguistic.csv", "responses.csv"]
    task = DBTaskResult.objects.get()
    assert (str(task.id), task.args_kwargs["args"]) == (job.task_id, [job.pk])
    status = rclient.get(reverse("import-job-status", args=[job.pk])).json()
    assert (status["status"], status["label"], status["problems"]) == ("queued", "Queued", [])
    page = rclient.get(job.get_absolute_url()).content.decode()
    assert 'id="background-progress"' in page and "modeling/progress.js" in page

    assert _work() == 1

    job.refresh_from_db()
    study = Study.objects.get(slug="paper")
    assert (job.status, job.study, job.problems, job.uploads) == ("finished", study, [], {})
    assert (job.progress_stage, job.progress_done, job.progress_total) == ("imported", 2, 2)
    assert job.result_url == reverse("modeling:study", args=["paper"])
    assert job.finished_at is not None
    assert Participant.objects.filter(study=study).count() == 158
    assert stored_files(settings) == []
    status = rclient.get(reverse("import-job-status", args=[job.pk])).json()
    assert (status["status"], status["url"]) == ("finished", job.result_url)
    page = rclient.get(job.get_absolute_url()).content.decode()
    assert f'<a href="{job.result_url}">{study.title}</a>' in page


def test_a_failing_job_keeps_its_problems_and_writes_nothing_of_the_import(
    rclient, imported_study, pair, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 100
    Participant.objects.filter(study=imported_study).delete()
    ImportedStatus.objects.all().delete()
    bad = {**pair, "responses": pair["responses"].replace(b",m1,", b",m9,", 1)}
    response = post(rclient, into(imported_study), bad)
    job = ImportJob.objects.get()
    assert response["Location"] == job.get_absolute_url()

    _work()

    job.refresh_from_db()
    assert job.status == "failed" and job.study is None and job.uploads == {}
    assert job.problems and all(p.startswith("responses.csv:") for p in job.problems)
    assert "monologue 'm9'" in job.problems[0]
    assert ImportedStatus.objects.count() == 0 and Participant.objects.count() == 0
    assert stored_files(settings) == []
    status = rclient.get(reverse("import-job-status", args=[job.pk])).json()
    assert (status["status"], status["problems"]) == ("failed", job.problems)
    page = rclient.get(job.get_absolute_url()).content.decode()
    assert "nothing was imported" in page and "monologue &#x27;m9&#x27;" in page
    assert f'href="{into(imported_study)}"' in page  # to try again


def test_an_unexpected_error_fails_the_job_with_a_plain_message(
    rclient, pair, settings, database_tasks, monkeypatch, caplog
):
    settings.BACKGROUND_IMPORT_BYTES = 100

    def broken(**kwargs):
        raise RuntimeError("disk on fire")

    post(rclient, NEW, pair, slug="paper")
    monkeypatch.setattr("modeling.import_jobs.engine_data_import", broken)
    _work()
    job = ImportJob.objects.get()
    assert job.status == "failed" and job.uploads == {}
    assert job.problems == [
        "The import stopped with an unexpected error (RuntimeError: disk on fire); the server's "
        "log has the details. Nothing was imported."
    ]
    assert "Import #" in caplog.text and stored_files(settings) == []


def test_a_job_is_run_once(pair, settings, database_tasks, rclient):
    from studies.import_jobs import import_job_execute

    settings.BACKGROUND_IMPORT_BYTES = 100
    post(rclient, NEW, pair, slug="paper")
    job = ImportJob.objects.get()
    _work()
    again = import_job_execute(job_id=job.pk, work=lambda *args: pytest.fail("run twice"))
    assert again.status == "finished"


def test_a_queued_job_that_no_worker_takes_says_how_to_start_one(
    rclient, pair, settings, database_tasks
):
    settings.BACKGROUND_IMPORT_BYTES = 100
    post(rclient, NEW, pair, slug="paper")
    job = ImportJob.objects.get()
    url = reverse("import-job-status", args=[job.pk])
    assert rclient.get(url).json()["hint"] == ""
    ImportJob.objects.filter(pk=job.pk).update(progress_at=job.created_at.replace(year=2000))
    assert "manage.py worker" in rclient.get(url).json()["hint"]


# --- who may open the pages --------------------------------------------------------------------


@pytest.fixture
def a_job(researcher):
    return ImportJob.objects.create(
        kind="engine_data", status="failed", problems=["x"], created_by=researcher
    )


def test_anonymous_users_are_sent_to_log_in_and_annotators_refused(client, imported_study, a_job):
    urls = [
        into(imported_study),
        NEW,
        a_job.get_absolute_url(),
        reverse("import-job-status", args=[a_job.pk]),
    ]
    for url in urls:
        response = client.get(url)
        assert response.status_code == 302 and "/accounts/login/" in response["Location"]
    client.force_login(AnnotatorFactory())
    for url in urls:
        assert client.get(url).status_code == 403
        assert client.post(url).status_code in (403, 405)
    before = written()
    assert post(client, NEW, {"linguistic": b"x", "responses": b"y"}, slug="x").status_code == 403
    assert written() == before


def test_researchers_open_the_pages_and_missing_jobs_are_404(rclient, imported_study, a_job):
    for url in [into(imported_study), NEW, a_job.get_absolute_url()]:
        assert rclient.get(url).status_code == 200
    assert rclient.get(reverse("import-job-status", args=[a_job.pk])).json()["problems"] == ["x"]
    assert rclient.get(reverse("import-job", args=[a_job.pk + 1])).status_code == 404
    assert rclient.get(reverse("import-job-status", args=[a_job.pk + 1])).status_code == 404
    assert rclient.get(reverse("modeling:data_import", args=["nope"])).status_code == 404


def test_the_reader_names_an_upload_by_its_role():
    path = imports.NamedPath("/tmp/x/linguistic.csv", "linguistic.csv")
    assert (str(path), Path(path)) == ("linguistic.csv", Path("/tmp/x/linguistic.csv"))
