"""Model runs and plans in the background: queued, running, finished or failed, and who may follow them."""

import logging
import os
import socket
import time
from datetime import timedelta

import pytest
from django.core.management import call_command
from django.db import IntegrityError, transaction
from django.urls import reverse
from django.utils import timezone
from django_tasks_db.models import DBTaskResult

from modeling.models import ModelRun, StudyPlan
from modeling.services import computations, errors, runs
from modeling.services.plans import plan_enqueue
from modeling.services.runs import model_run_enqueue, model_run_execute
from studies.computations import STALLED_AFTER, computation_claim, computation_heartbeat
from survey.models import Participant
from tests.factories import AnnotatorFactory, ResearcherFactory, UserFactory
from tests.worker import queue_worker

pytestmark = pytest.mark.django_db


def _work() -> int:
    """Run every queued task as a worker would, until the queue is empty; return how many ran."""
    before = DBTaskResult.objects.exclude(status="READY").count()
    queue_worker().run()
    return DBTaskResult.objects.exclude(status="READY").count() - before


def test_a_queued_run_is_computed_by_the_worker_with_its_progress(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=250)
    assert run.status == "queued" and run.inputs is not None
    task = DBTaskResult.objects.get()
    assert (str(task.id), task.status, task.args_kwargs["args"]) == (run.task_id, "READY", [run.pk])
    assert _work() == 1
    run.refresh_from_db()
    assert run.status == "finished" and run.inputs is None
    assert run.n_participants == 158 and run.evaluation.to_dict()["options"]["bootstrap"] == 250
    # The last stage the engine reported, at its end.
    assert (run.progress_stage, run.progress_done, run.progress_total) == (
        "bootstrap replicates",
        250,
        250,
    )
    task.refresh_from_db()
    assert (task.status, task.return_value, task.worker_ids) == (
        "SUCCESSFUL",
        "finished",
        ["test-worker"],
    )


def test_the_worker_draws_the_report_figures_so_the_download_draws_none(
    database_tasks, imported_study, client, monkeypatch
):
    from modeling import figures

    run = model_run_enqueue(study=imported_study, bootstrap=0)
    _work()
    run.refresh_from_db()
    client.force_login(ResearcherFactory())

    def undrawn(*args, **kwargs):
        raise AssertionError("a figure was drawn in the request")

    monkeypatch.setattr(figures, "render", undrawn)
    response = client.get(reverse("modeling:download", args=[imported_study.slug, run.pk]))
    assert response.status_code == 200 and response.content.count(b"<svg") >= 3


def test_the_run_evaluates_the_data_as_it_was_when_it_was_queued(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    Participant.objects.filter(study=imported_study).first().delete()
    _work()
    run.refresh_from_db()
    assert run.status == "finished" and run.n_participants == 158
    # The data has changed since: a new run is a different run.
    again = model_run_enqueue(study=imported_study, bootstrap=0)
    assert again.pk != run.pk and again.fingerprint != run.fingerprint


def test_an_identical_queued_run_is_returned_not_queued_twice(database_tasks, imported_study):
    first = model_run_enqueue(study=imported_study, bootstrap=0)
    second = model_run_enqueue(study=imported_study, bootstrap=0)
    assert second.pk == first.pk and second.status == "queued"
    assert ModelRun.objects.count() == 1 and DBTaskResult.objects.count() == 1
    _work()
    assert model_run_enqueue(study=imported_study, bootstrap=0).status == "finished"
    assert DBTaskResult.objects.count() == 1


def test_a_run_taken_by_another_worker_is_not_computed_twice(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    ModelRun.objects.filter(pk=run.pk).update(status="running")
    assert model_run_execute(run_id=run.pk).status == "running"
    assert ModelRun.objects.get(pk=run.pk).evaluation_json == ""


def test_bad_data_fails_with_the_engines_problems(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    inputs = run.inputs
    header, first, *rest = inputs["linguistic.csv"].splitlines(keepends=True)
    inputs["linguistic.csv"] = "".join([header, first.rsplit(",", 3)[0] + ",0.5,0,0\n", *rest])
    ModelRun.objects.filter(pk=run.pk).update(inputs=inputs)
    _work()
    run.refresh_from_db()
    assert run.status == "failed" and not run.error_unexpected
    assert run.error.startswith("linguistic.csv:2:") and "/tmp" not in run.error


def test_an_unexpected_error_fails_with_a_plain_message_and_is_retried(
    database_tasks, imported_study, monkeypatch, caplog
):
    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    working = runs.evaluate
    monkeypatch.setattr(runs, "evaluate", broken)
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    with caplog.at_level(logging.ERROR, logger="modeling.services"):
        _work()
    run.refresh_from_db()
    assert run.status == "failed" and run.error_unexpected
    assert (
        "unexpected error (RuntimeError: disk full)" in run.error and "Traceback" not in run.error
    )
    assert any(r.exc_info and "disk full" in str(r.exc_info[1]) for r in caplog.records)
    monkeypatch.setattr(runs, "evaluate", working)
    again = model_run_enqueue(study=imported_study, bootstrap=0)
    assert again.pk == run.pk and again.status == "queued" and again.error == ""
    _work()
    again.refresh_from_db()
    assert again.status == "finished"


def test_a_run_left_running_by_a_killed_worker_fails_and_is_retried(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    busy = model_run_enqueue(study=imported_study, bootstrap=0, alpha=1)
    ModelRun.objects.filter(pk=busy.pk).update(status="running", progress_at=timezone.now())
    # A worker took it, then was killed: the row says running and its progress stops.
    silent = timezone.now() - STALLED_AFTER - timedelta(seconds=1)
    ModelRun.objects.filter(pk=run.pk).update(status="running", progress_at=silent)
    assert computations.computations_stalled_fail() == 1
    run.refresh_from_db()
    assert run.status == "failed" and run.error_unexpected
    assert run.error == (
        "The run was left unfinished: its worker stopped while computing it. "
        "Start it again to retry."
    )
    assert ModelRun.objects.get(pk=busy.pk).status == "running"
    again = model_run_enqueue(study=imported_study, bootstrap=0)
    assert again.pk == run.pk and again.status == "queued" and again.error == ""


def test_a_running_row_names_its_worker_and_is_failed_once_its_heartbeat_is_a_minute_old(
    database_tasks, imported_study, settings
):
    settings.COMPUTATION_HEARTBEAT_SECONDS = 15
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    assert (run.worker, run.heartbeat_at) == ("", None)
    assert computation_claim(ModelRun, run.pk)
    run.refresh_from_db()
    assert run.worker == f"{socket.gethostname()}:{os.getpid()}" and run.heartbeat_at
    # Progress long ago means nothing while the heartbeat is fresh (a long stage).
    long_ago = timezone.now() - STALLED_AFTER - timedelta(minutes=1)
    ModelRun.objects.filter(pk=run.pk).update(progress_at=long_ago)
    assert computations.computations_stalled_fail() == 0
    ModelRun.objects.filter(pk=run.pk).update(heartbeat_at=timezone.now() - timedelta(seconds=59))
    assert computations.computations_stalled_fail() == 0
    ModelRun.objects.filter(pk=run.pk).update(heartbeat_at=timezone.now() - timedelta(seconds=61))
    assert computations.computations_stalled_fail() == 1
    again = model_run_enqueue(study=imported_study, bootstrap=0)
    assert (again.pk, again.status, again.worker, again.heartbeat_at) == (
        run.pk,
        "queued",
        "",
        None,
    )


@pytest.mark.django_db(transaction=True)
def test_the_heartbeat_beats_within_a_stage_that_reports_nothing_and_stops_with_it(
    database_tasks, imported_study, settings
):
    settings.COMPUTATION_HEARTBEAT_SECONDS = 0.05
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    assert computation_claim(ModelRun, run.pk)
    claimed_at = ModelRun.objects.get(pk=run.pk).heartbeat_at
    with computation_heartbeat(ModelRun, run.pk):
        time.sleep(0.5)  # a long stage: no progress reported
        beaten_at = ModelRun.objects.get(pk=run.pk).heartbeat_at
    assert beaten_at > claimed_at
    time.sleep(0.2)  # the thread ends at its next beat at the latest
    last = ModelRun.objects.get(pk=run.pk).heartbeat_at
    time.sleep(0.3)
    assert ModelRun.objects.get(pk=run.pk).heartbeat_at == last


def test_a_queued_row_cannot_have_a_heartbeat(database_tasks, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    with pytest.raises(IntegrityError), transaction.atomic():
        ModelRun.objects.filter(pk=run.pk).update(worker="host:1", heartbeat_at=timezone.now())
    with pytest.raises(IntegrityError), transaction.atomic():
        ModelRun.objects.filter(pk=run.pk).update(status="running", heartbeat_at=timezone.now())


def test_a_plan_left_running_by_a_killed_worker_fails_when_the_next_is_queued(
    database_tasks, imported_study
):
    stuck = plan_enqueue(study=imported_study, grid=[2], replicates=1)
    silent = timezone.now() - STALLED_AFTER - timedelta(seconds=1)
    StudyPlan.objects.filter(pk=stuck.pk).update(status="running", progress_at=silent)
    plan_enqueue(study=imported_study, grid=[2], replicates=1)
    stuck.refresh_from_db()
    assert stuck.status == "failed" and stuck.error.startswith("The plan was left unfinished")


def test_a_study_without_data_is_refused_at_once_and_nothing_is_queued(database_tasks):
    from tests.factories import StudyFactory

    with pytest.raises(errors.ModelingError, match="no survey responses"):
        model_run_enqueue(study=StudyFactory())
    assert not ModelRun.objects.exists() and not DBTaskResult.objects.exists()


def test_a_queued_plan_reports_simulated_studies_done(database_tasks, imported_study):
    plan = plan_enqueue(study=imported_study, grid=[2, 4], replicates=3)
    assert (plan.status, plan.progress_done, plan.progress_total) == ("queued", 0, 6)
    assert plan.answer == ""
    call_command("worker", "--batch", stdout=open("/dev/null", "w"))  # noqa: SIM115
    plan.refresh_from_db()
    assert (plan.status, plan.progress_done, plan.progress_total) == ("finished", 6, 6)
    assert plan.progress_stage == "4 per cell" and plan.answer


def test_a_plan_whose_pilot_was_deleted_fails_and_says_why(database_tasks, imported_study):
    from modeling.services.runs import model_run_create

    pilot = model_run_create(study=imported_study, bootstrap=0)
    plan = plan_enqueue(study=imported_study, run=pilot, grid=[2], replicates=1)
    pilot_pk = pilot.pk
    pilot.delete()
    _work()
    plan.refresh_from_db()
    assert plan.status == "failed" and plan.error == f"Its pilot run #{pilot_pk} was deleted."


def _status(client, run) -> dict:
    url = reverse("modeling:run_status", args=[run.study.slug, run.pk])
    response = client.get(url)
    assert response.status_code == 200 and response["Cache-Control"] == "no-store"
    return response.json()


def test_the_status_says_queued_then_how_to_start_a_worker(database_tasks, client, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    client.force_login(ResearcherFactory())
    status = _status(client, run)
    assert (status["status"], status["label"], status["hint"]) == ("queued", "Queued", "")
    ModelRun.objects.filter(pk=run.pk).update(progress_at=run.progress_at - timedelta(minutes=1))
    assert "manage.py worker" in _status(client, run)["hint"]
    ModelRun.objects.filter(pk=run.pk).update(
        status="running", progress_stage="csf_ml folds", progress_done=12, progress_total=32
    )
    status = _status(client, run)
    assert (status["progress"], status["hint"]) == ("csf_ml folds 12 of 32", "")
    _work()
    assert ModelRun.objects.get(pk=run.pk).status == "running"  # not queued: no worker takes it


def test_pages_show_each_state(database_tasks, client, imported_study, monkeypatch):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    client.force_login(ResearcherFactory())
    page = client.get(run.get_absolute_url()).content.decode()
    status_url = reverse("modeling:run_status", args=[imported_study.slug, run.pk])
    assert f'data-status-url="{status_url}"' in page and "Queued" in page
    assert "modeling/progress.js" in page
    listing = client.get(reverse("modeling:study", args=[imported_study.slug])).content.decode()
    assert 'data-state="queued"' in listing
    monkeypatch.setattr(runs, "evaluate", lambda *a, **k: 1 / 0)
    _work()
    page = client.get(run.get_absolute_url()).content.decode()
    assert "ZeroDivisionError" in page and "data-status-url" not in page
    plan = plan_enqueue(study=imported_study, grid=[2], replicates=2)
    page = client.get(plan.get_absolute_url()).content.decode()
    assert "simulated studies 0 of 2" in page and "data-status-url" in page
    figure = reverse("modeling:plan_figure", args=[imported_study.slug, plan.pk, "svg"])
    assert client.get(figure).status_code == 404


def test_the_status_endpoints_are_for_researchers_only(database_tasks, client, imported_study):
    run = model_run_enqueue(study=imported_study, bootstrap=0)
    plan = plan_enqueue(study=imported_study, grid=[2], replicates=1)
    urls = [
        reverse("modeling:run_status", args=[imported_study.slug, run.pk]),
        reverse("modeling:plan_status", args=[imported_study.slug, plan.pk]),
    ]
    for url in urls:
        # Anonymous, and a participant, who has no account (only the token in their step URLs).
        response = client.get(url)
        assert response.status_code == 302 and "/accounts/login/" in response["Location"]
    client.get(f"/s/{imported_study.slug}/")
    for url in urls:
        assert client.get(url).status_code == 302
    for user in (AnnotatorFactory(), UserFactory()):
        client.force_login(user)
        for url in urls:
            assert client.get(url).status_code == 403
    # Every researcher works on every study: another researcher than the run's may follow it.
    run.created_by = ResearcherFactory()
    run.save(update_fields=["created_by"])
    client.force_login(ResearcherFactory())
    for url in urls:
        assert client.get(url).json()["status"] == "queued"
    missing = reverse("modeling:run_status", args=[imported_study.slug, run.pk + 100])
    assert client.get(missing).status_code == 404
    assert client.get(missing).json() == {"detail": "No such model run."}
    assert client.post(urls[0]).status_code == 405
    assert StudyPlan.objects.get().status == "queued"


def test_the_command_line_computes_a_queued_run_itself_and_leaves_a_running_one(
    database_tasks, imported_study
):
    from django.core.management.base import CommandError

    from modeling.services.runs import model_run_create

    queued = model_run_enqueue(study=imported_study, bootstrap=0, alpha=1)
    run = model_run_create(study=imported_study, bootstrap=0, alpha=1)
    assert run.pk == queued.pk and run.status == "finished"
    assert _work() == 1  # the queued task finds the run done and changes nothing
    assert ModelRun.objects.get(pk=run.pk).status == "finished"
    running = model_run_enqueue(study=imported_study, bootstrap=0)
    ModelRun.objects.filter(pk=running.pk).update(status="running")
    with pytest.raises(CommandError, match="being computed by a background worker"):
        call_command("evaluate_study", imported_study.slug, "--bootstrap", "0", "--source", "gold")
