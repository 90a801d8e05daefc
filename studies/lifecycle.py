"""Move a study through its life cycle: draft, live (participants may enter), closed."""

from typing import Any

from django.db import transaction

from studies.models import Study, StudyChange
from studies.readiness import readiness_errors

# How the study's history names a reopening (survey's audit log shows these too).
REOPENED = "Reopened the study."


class LifecycleRefused(Exception):
    """A launch, close or reopen that is not possible now; problems say why."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__("; ".join(problems))
        self.problems = list(problems)


def _locked(study: Study) -> Study:
    # The row lock orders a launch and a close clicked at once in two tabs: the second sees
    # the first one's status and is refused instead of undoing it.
    return Study.objects.select_for_update().get(pk=study.pk)


def _move(*, study: Study, locked: Study, to: str, user: Any, what: str) -> Study:
    locked.status = to
    locked.save(update_fields=["status"])
    StudyChange.objects.create(
        study=locked, user=user if user is not None and user.is_authenticated else None, what=what
    )
    study.status = to
    return locked


def _refuse_unready(study: Study, verb: str) -> None:
    errors = readiness_errors(study=study)
    if errors:
        raise LifecycleRefused(
            [f"The study cannot be {verb}: fix these first."] + [e.message for e in errors]
        )


@transaction.atomic
def study_launch(*, study: Study, user: Any = None) -> Study:
    """Open a draft study to participants; refuse while its readiness check lists an error."""
    locked = _locked(study)
    if locked.status == Study.LIVE:
        raise LifecycleRefused(["The study is live already."])
    if locked.status == Study.CLOSED:
        raise LifecycleRefused(["The study is closed: reopen it instead of launching it."])
    _refuse_unready(locked, "launched")
    return _move(study=study, locked=locked, to=Study.LIVE, user=user, what="Launched the study.")


@transaction.atomic
def study_close(*, study: Study, user: Any = None) -> Study:
    """Stop new participants from entering a live study; every datum and running participation stays."""
    locked = _locked(study)
    if locked.status != Study.LIVE:
        raise LifecycleRefused(["Only a live study can be closed."])
    return _move(study=study, locked=locked, to=Study.CLOSED, user=user, what="Closed the study.")


@transaction.atomic
def study_reopen(*, study: Study, user: Any = None) -> Study:
    """Open a closed study to participants again; refuse while its readiness check lists an error."""
    locked = _locked(study)
    if locked.status != Study.CLOSED:
        raise LifecycleRefused(["Only a closed study can be reopened."])
    # The material may have changed while the study was closed, so it is checked again.
    _refuse_unready(locked, "reopened")
    return _move(study=study, locked=locked, to=Study.LIVE, user=user, what=REOPENED)
