"""The rating item's forms taken from a finished model run's referring_forms.choices."""

import itertools
import json

import pytest
from django.urls import reverse

from modeling.models import ModelRun
from survey.models import SourceForm
from tests.factories import ResearcherFactory, StudyFactory
from tests.survey.rating_fixtures import run_choices

pytestmark = pytest.mark.django_db
FINGERPRINTS = (f"{n:064x}" for n in itertools.count())


def finished(study, user, *, choices=None) -> ModelRun:
    """Store a finished run of study whose evaluation holds only the form models' choices."""
    evaluation = {"referring_forms": {"choices": choices}} if choices is not None else {}
    return ModelRun.objects.create(
        study=study,
        fingerprint=next(FINGERPRINTS),
        status=ModelRun.Status.FINISHED,
        table=[],
        counts=[],
        evaluation_json=json.dumps(evaluation),
        created_by=user,
    )


def take(client, study, run):
    return client.post(reverse("modeling:rating_forms", args=[study.slug]), {"run": run.pk})


def test_the_button_takes_the_forms_of_the_chosen_run(demo_study, rclient, researcher):
    run = finished(demo_study, researcher, choices=run_choices(demo_study))
    response = take(rclient, demo_study, run)
    assert response["Location"] == reverse("survey:rating", args=[demo_study.slug])
    objects = demo_study.scene_objects.count()
    assert SourceForm.objects.filter(study=demo_study).count() == 16 * objects * 5
    assert set(SourceForm.objects.values_list("taken_from", flat=True)) == {f"model run {run.pk}"}
    page = rclient.get(response["Location"]).content.decode()
    assert f"{16 * objects * 5} forms taken from model run {run.pk}." in page
    assert f"The forms were taken from model run {run.pk}." in page


def test_the_researchers_own_latest_finished_run_is_offered_first(demo_study, rclient, researcher):
    mine = finished(demo_study, researcher, choices=[])
    finished(demo_study, ResearcherFactory(), choices=[])
    ModelRun.objects.create(
        study=demo_study,
        fingerprint=next(FINGERPRINTS),
        status=ModelRun.Status.QUEUED,
        created_by=researcher,
    )
    page = rclient.get(reverse("survey:rating", args=[demo_study.slug])).content.decode()
    assert f"Take forms from run {mine.pk}</button>" in page
    assert f'<option value="{mine.pk}" selected>' in page
    offered = page.split('id="rating-forms-run"')[1].split("</select>")[0]
    assert offered.count("<option value=") == 2  # finished runs only


def test_a_run_without_forms_or_of_another_study_changes_nothing(demo_study, rclient, researcher):
    taken = finished(demo_study, researcher, choices=run_choices(demo_study))
    take(rclient, demo_study, taken)
    before = SourceForm.objects.count()
    no_forms = finished(demo_study, researcher)
    page = rclient.get(take(rclient, demo_study, no_forms)["Location"]).content.decode()
    assert f"Model run {no_forms.pk} chose no referring forms" in page
    bad = run_choices(demo_study)
    bad[3]["forms"]["rfs_tree"] = "those"
    broken = finished(demo_study, researcher, choices=bad)
    page = rclient.get(take(rclient, demo_study, broken)["Location"]).content.decode()
    assert "choice 4: rfs_tree chose an unknown form &#x27;those&#x27;." in page
    elsewhere = finished(StudyFactory(), researcher, choices=[])
    page = rclient.get(take(rclient, demo_study, elsewhere)["Location"]).content.decode()
    assert "Choose one of the study&#x27;s model runs." in page
    assert SourceForm.objects.count() == before
    assert set(SourceForm.objects.values_list("taken_from", flat=True)) == {f"model run {taken.pk}"}


def test_the_demos_run_gives_a_form_of_every_model_for_every_cell_and_object(seeded_demo):
    from modeling.rating_forms import rating_forms_take

    run = (
        ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED)
        .order_by("-pk")
        .first()
    )
    stored = rating_forms_take(run=run)
    cells = 16 * seeded_demo.scene_objects.count()
    forms = SourceForm.objects.filter(study=seeded_demo)
    assert stored == forms.count()
    for model in ("rfs_tree", "rfs_gh", "rfs_majority", "rfs_indefinite"):
        # Every model chooses a form everywhere; only one without words (other) is left out.
        assert 0 < forms.filter(source=model).count() <= cells
    assert set(forms.filter(source="rfs_indefinite").values_list("form", flat=True)) == {"a_N"}
    # The speaker referred to few objects right after a prefix: human is there only then.
    assert 0 < forms.filter(source="human").count() < cells
