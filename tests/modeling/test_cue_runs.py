"""Model runs with a study's cues: cues.csv from the cue annotations, the report's cue section."""

import io

import numpy as np
import pandas as pd
import pytest
from django.contrib.auth.models import User
from django.urls import reverse
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient

from modeling.cue_data import cues_table, run_cues, study_has_cues
from modeling.engine.io import read_cues
from modeling.engine.multimodal import MULTIMODAL_MODELS
from modeling.models import ModelRun
from modeling.selectors import engine_tables
from modeling.services.data import data_fingerprint, engine_data_export
from studies.models import Study

pytestmark = pytest.mark.django_db


@pytest.fixture
def tea(seeded_demo):
    return Study.objects.get(slug="tea-kitchen")


@pytest.fixture
def tea_run(tea):
    return ModelRun.objects.get(study=tea, train_on="this")


def test_a_run_of_a_study_with_cues_evaluates_the_models_with_cues(tea, tea_run, seeded_demo):
    assert tea_run.is_finished, tea_run.error
    assert "cues.csv" not in (tea_run.inputs or {})
    models = tea_run.evaluation.models
    assert set(MULTIMODAL_MODELS) <= set(models)
    assert tea_run.evaluation.options.protocol == 3
    assert tea_run.evaluation.table_mm.shape == (3, 9, 3)
    assert np.asarray(tea_run.table_mm).shape == (3, 9, 3)
    # Every prediction carries the cue the study's annotations give its step and object.
    linguistic, _ = engine_tables(study=tea)
    cues = cues_table(study=tea, linguistic=linguistic).set_index(
        ["monologue", "utterance", "object"]
    )
    for row in tea_run.evaluation.predictions:
        expected = cues.loc[(row.monologue, row.utterance, row.object)].tolist()
        assert row.cues == pytest.approx(expected)
    # The first demo study has no cues: its run is as it always was.
    plain = ModelRun.objects.get(study=seeded_demo)
    assert plain.table_mm is None and plain.n_predictions == 128
    assert not set(MULTIMODAL_MODELS) & set(plain.evaluation.models)
    assert not study_has_cues(study=seeded_demo)


def test_cues_change_the_runs_fingerprint_and_never_read_as_forms():
    a, b = b"linguistic", b"responses"
    assert data_fingerprint(a, b) != data_fingerprint(a, b, None, b"x")
    assert data_fingerprint(a, b, b"x") != data_fingerprint(a, b, None, b"x")
    assert data_fingerprint(a, b, b"x", b"y") != data_fingerprint(a, b, b"x")


def test_a_study_without_counted_cues_or_with_other_steps_runs_without_cues(tea):
    linguistic, _ = engine_tables(study=tea)
    assert run_cues(study=tea, linguistic=linguistic) is not None
    # An imported table of other steps (m1 with three, not four): no cues rather than a failure.
    other_steps = linguistic[~((linguistic["monologue"] == "m1") & (linguistic["utterance"] == 4))]
    assert (
        cues_table(
            study=tea, linguistic=other_steps.assign(utterance=other_steps["utterance"] + 10)
        )
        is None
    )
    assert cues_table(study=tea, linguistic=linguistic.iloc[0:0]) is None


def test_the_engine_data_export_holds_cues_csv(tea, tmp_path):
    paths = engine_data_export(study=tea, directory=tmp_path)
    assert [p.name for p in paths] == ["linguistic.csv", "responses.csv", "forms.csv", "cues.csv"]
    cues = read_cues(tmp_path / "cues.csv").astype({"gaze": float, "gesture": float})
    assert len(cues) == 50 and ((cues["gaze"] > 0) | (cues["gesture"] > 0)).sum() == 20


def test_the_report_answers_does_adding_cues_help(client, tea, tea_run, seeded_demo):
    client.force_login(User.objects.get(username="researcher"))
    page = client.get(tea_run.get_absolute_url()).content.decode()
    assert '<section class="card" id="cues">' in page and "Does adding cues help?" in page
    section = page.split('id="cues"')[1].split("</section>")[0]
    assert 'id="cues-verdict"' in section and "with cues the ML-model" in section
    # The 27-row tables as heat maps, beside fsm_mm's.
    for table in ("cue-table", "cue-ml-table", "cue-fsm-table"):
        rows = section.split(f'id="{table}"')[1].split("</table>")[0].count('<th scope="row">')
        assert rows == 27, table
    assert "(F, N, gaze)" in section and "shade-" in section
    # Accuracy and log-loss side by side, and the tests in plain words.
    assert section.count("<tr data-model=") == 4 and section.count("<li data-model=") == 4
    assert "exact McNemar p" in section and "Holm" in section
    assert 'data-figure="table-mm"' in section
    figure = client.get(reverse("modeling:figure", args=[tea.slug, tea_run.pk, "table-mm", "svg"]))
    assert figure.status_code == 200 and figure["Content-Type"] == "image/svg+xml"
    table = client.get(reverse("modeling:table", args=[tea.slug, tea_run.pk, "table_mm"]))
    assert table.status_code == 200
    frame = pd.read_csv(io.StringIO(table.content.decode()))
    assert len(frame) == 27 and list(frame.columns[:3]) == ["previous", "linguistic", "cue"]
    # A run without cues has no such section, figure or table.
    plain = ModelRun.objects.get(study=seeded_demo)
    assert 'id="cues"' not in client.get(plain.get_absolute_url()).content.decode()
    for url in (
        reverse("modeling:figure", args=[seeded_demo.slug, plain.pk, "table-mm", "svg"]),
        reverse("modeling:table", args=[seeded_demo.slug, plain.pk, "table_mm"]),
    ):
        assert client.get(url).status_code == 404


def test_the_model_json_and_the_robot_carry_the_table_with_cues(client, tea, tea_run):
    researcher = User.objects.get(username="researcher")
    client.force_login(researcher)
    model = client.get(reverse("modeling:model", args=[tea.slug, tea_run.pk])).json()
    assert len(model["table_mm"]) == 27 and model["cue_statuses"] == ["none", "gaze", "gesture"]
    robot = APIClient()
    robot.credentials(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=researcher).key}")
    body = {"run": tea_run.pk, "utterance": {"kettle": "T"}, "cues": {"mug": "gesture"}}
    response = robot.post("/api/engine/observe", body, format="json")
    assert response.status_code == 200, response.content
    assert set(response.json()["beliefs"]) == set(tea_run.object_slugs)


def test_a_run_trained_on_another_study_compares_the_cues_with_its_leave_one_out_twins(client, tea):
    from modeling.cue_report import cue_section

    both = ModelRun.objects.get(study=tea, train_on="both")
    section = cue_section(both.evaluation)
    assert [(p["without"], p["with"]) for p in section["pairs"]] == [
        ("csf_uniform_loo", "csf_mm_uniform"),
        ("csf_informed_loo", "csf_mm_informed"),
        ("csf_ml_loo", "csf_mm_ml"),
        ("fsm", "fsm_mm"),
    ]
    assert section["headline"]["with"] == "csf_mm_ml"
    client.force_login(User.objects.get(username="researcher"))
    page = client.get(both.get_absolute_url()).content.decode()
    assert "ML-model, leave-one-out on the test study" in page.split('id="cues"')[1]
