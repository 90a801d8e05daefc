"""Training on other studies: the run form's choice, what a run records, and its report."""

import hashlib
import json

import pytest
from django.urls import reverse

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ModelRun
from modeling.services.data import engine_data_export
from modeling.services.errors import ModelingError
from modeling.services.runs import model_run_create

RUN_FORM = {
    "alpha": 0,
    "ml_alpha": 0,
    "fsm": "W",
    "q1_only": "in_focus",
    "source": "gold",
    "seed": 0,
    "bootstrap": 0,
}


@pytest.fixture
def other_study(db, tmp_path_factory):
    """Create study sim-b: another scene and task (3 monologues of 3 utterances, 5 objects)."""
    from modeling.imports import engine_data_import

    simulated = simulate_study(
        n_monologues=3,
        n_utterances=3,
        n_objects=5,
        n_annotators=1,
        annotator_noise=0.0,
        n_participants=90,
        seed=11,
    )
    folder = tmp_path_factory.mktemp("other-study")
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, folder)
    study, _, _ = engine_data_import(
        slug="sim-b",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    return study


def _post(client, study, **fields):
    data = {**RUN_FORM, **fields}
    return client.post(reverse("modeling:run_create", args=[study.slug]), data)


@pytest.mark.django_db
def test_the_form_offers_only_other_studies_with_data(
    client, imported_study, other_study, demo_study, researcher
):
    client.force_login(researcher)
    page = client.get(reverse("modeling:study", args=[imported_study.slug])).content.decode()
    select = page.split('name="train_studies"')[1].split("</select>")[0]
    assert 'value="sim-b"' in select
    assert 'value="sim"' not in select and 'value="ofai-tube"' not in select
    assert 'name="train_on" value="other"' in page and 'name="ml_alpha"' in page


@pytest.mark.django_db
def test_a_study_alone_is_told_there_is_nothing_to_train_on(client, imported_study, researcher):
    client.force_login(researcher)
    page = client.get(reverse("modeling:study", args=[imported_study.slug])).content.decode()
    assert "data-no-training-studies" in page
    response = _post(client, imported_study, train_on="other")
    assert response.status_code == 400
    assert "No other study has linguistic statuses and survey responses" in (
        response.content.decode()
    )
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"train_on": "elsewhere"}, "Select a valid choice. elsewhere is not one of"),
        ({"train_on": "other"}, "Choose at least one other study to train on."),
        ({"train_on": "both"}, "Choose at least one other study to train on."),
        (
            {"train_on": "this", "train_studies": ["sim-b"]},
            "Other studies are only trained on with “Other studies” or “Both”",
        ),
        # A study without data, and the test study itself, are not choices.
        (
            {"train_on": "other", "train_studies": ["ofai-tube"]},
            "Select a valid choice. ofai-tube is not one of the available choices.",
        ),
        (
            {"train_on": "other", "train_studies": ["sim"]},
            "Select a valid choice. sim is not one of the available choices.",
        ),
        ({"train_on": "other", "train_studies": ["sim-b"], "ml_alpha": "-1"}, "greater than"),
        ({"ml_alpha": "lots"}, "Enter a number."),
    ],
)
def test_the_form_rejects_bad_training_choices(
    client, imported_study, other_study, demo_study, researcher, fields, message
):
    client.force_login(researcher)
    response = _post(client, imported_study, **fields)
    assert response.status_code == 400
    assert message in response.content.decode()
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_the_service_names_a_training_study_without_data(imported_study, demo_study):
    with pytest.raises(ModelingError) as caught:
        model_run_create(
            study=imported_study, train_on="other", train_studies=[demo_study], bootstrap=0
        )
    assert caught.value.problems == [
        "Study ofai-tube, chosen to train on, has no linguistic statuses yet: no annotator has "
        "submitted a monologue and nothing is adjudicated.",
        "Study ofai-tube, chosen to train on, has no survey responses yet.",
    ]
    for train_on, studies, problem in (
        ("other", [imported_study], "Study sim cannot be trained on as another study"),
        ("this", [demo_study], "only trained on with train_on 'other' or 'both'"),
        ("sideways", [], "train_on must be one of this, other, both, not 'sideways'."),
    ):
        with pytest.raises(ModelingError, match=problem):
            model_run_create(
                study=imported_study, train_on=train_on, train_studies=studies, bootstrap=0
            )
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_the_run_records_the_export_fingerprints_it_was_trained_on(
    client, imported_study, other_study, researcher, tmp_path
):
    client.force_login(researcher)
    response = _post(client, imported_study, train_on="both", train_studies=["sim-b"])
    run = ModelRun.objects.get()
    assert response.status_code == 302 and response["Location"] == run.get_absolute_url()
    assert run.is_finished and run.train_on == "both"
    # The same bytes the study's export writes, hashed as the command line hashes them.
    linguistic, responses = engine_data_export(study=other_study, directory=tmp_path)
    ling_bytes, resp_bytes = linguistic.read_bytes(), responses.read_bytes()
    [entry] = run.trained_on
    assert entry["study"] == "sim-b" and entry["title"] == other_study.title
    assert entry["linguistic_sha256"] == hashlib.sha256(ling_bytes).hexdigest()
    assert entry["responses_sha256"] == hashlib.sha256(resp_bytes).hexdigest()
    [recorded] = run.evaluation.to_dict()["options"]["train"]
    assert recorded == {
        "name": "sim-b",
        "fingerprint": entry["fingerprint"],
        "linguistic_sha256": entry["linguistic_sha256"],
        "responses_sha256": entry["responses_sha256"],
    }
    assert run.train_fingerprint and run.protocol == 2
    # Posting it again shows the same run; training on this study only is another run.
    assert (
        _post(client, imported_study, train_on="both", train_studies=["sim-b"])["Location"]
        == run.get_absolute_url()
    )
    own = _post(client, imported_study)
    assert ModelRun.objects.count() == 2
    this = ModelRun.objects.exclude(pk=run.pk).get()
    assert own["Location"] == this.get_absolute_url()
    assert this.trained_on == [] and this.train_on == "this" and this.train_fingerprint == ""


@pytest.mark.django_db
def test_the_run_equals_the_command_line_on_the_two_exports(imported_study, other_study, tmp_path):
    from modeling.engine.cli import main

    run = model_run_create(
        study=imported_study, train_on="other", train_studies=[other_study], bootstrap=0
    )
    test_l, test_r = engine_data_export(study=imported_study, directory=tmp_path / "test")
    train_l, train_r = engine_data_export(study=other_study, directory=tmp_path / "sim-b")
    out = tmp_path / "out"
    status = main(
        [
            "evaluate",
            "--linguistic",
            str(test_l),
            "--responses",
            str(test_r),
            "--train-linguistic",
            str(train_l),
            "--train-responses",
            str(train_r),
            "--bootstrap",
            "0",
            "--out",
            str(out),
        ]
    )
    assert status in (0, None)
    cli = json.loads((out / "evaluation.json").read_text(encoding="utf-8"))
    [cli_train] = cli["options"]["train"]
    [entry] = run.trained_on
    assert cli_train["fingerprint"] == entry["fingerprint"]
    assert cli_train["linguistic_sha256"] == entry["linguistic_sha256"]
    assert cli["accuracy"] == run.evaluation.to_dict()["accuracy"]
    assert cli["models"] == run.evaluation.to_dict()["models"]


@pytest.mark.django_db
def test_the_report_says_what_it_was_trained_on_and_shows_csf_ml(
    client, imported_study, other_study, researcher
):
    client.force_login(researcher)
    _post(client, imported_study, train_on="both", train_studies=["sim-b"])
    run = ModelRun.objects.get()
    page = client.get(run.get_absolute_url()).content.decode()
    head = page.split('id="trained-on">')[1].split("</p>")[0]
    assert head.startswith("<strong>Trained on:</strong> study ")
    assert f'(sim-b, fingerprint <code title="{run.trained_on[0]["fingerprint"]}">' in head
    assert run.trained_on[0]["fingerprint"][:16] in head
    assert "tested on this study" in head
    accuracy = page.split('id="accuracy-table"')[1].split("</table>")[0]
    for model in run.evaluation.to_dict()["models"]:
        assert f'data-model="{model}"' in accuracy, model
    for model in ("csf_ml", "csf_uniform_loo", "csf_ml_loo"):
        assert f'data-model="{model}"' in accuracy, model
    assert 'id="ml-table"' in page and 'id="ml-prior"' in page
    assert 'id="log-likelihood"' in page and "Two ways to estimate the table" in page
    pairs = (
        len(run.evaluation.to_dict()["models"]) * (len(run.evaluation.to_dict()["models"]) - 1) // 2
    )
    comparisons = page.split('id="comparisons-table"')[1].split("</table>")[0]
    assert comparisons.count("<tr>") == pairs + 1  # the header row and every pair
    svg = client.get(
        reverse("modeling:figure", args=[imported_study.slug, run.pk, "table", "svg"])
    ).content.decode()
    assert "Maximum-likelihood CSF" in svg and "Trained CSF table" in svg and "FSM W" in svg


@pytest.mark.django_db
def test_a_run_on_this_study_says_so_and_shows_csf_ml(client, imported_study, researcher):
    client.force_login(researcher)
    _post(client, imported_study)
    run = ModelRun.objects.get()
    page = client.get(run.get_absolute_url()).content.decode()
    assert '<p class="trained-on" id="trained-on"><strong>Trained and tested on this study' in page
    assert 'data-model="csf_ml"' in page and 'data-model="csf_ml_loo"' not in page
    assert run.evaluation.to_dict()["models"][-1] == "csf_ml"


@pytest.mark.django_db
def test_compare_aligns_a_transfer_run_with_a_run_on_this_study(
    client, imported_study, other_study, researcher
):
    a = model_run_create(study=imported_study, bootstrap=0)
    b = model_run_create(
        study=imported_study, train_on="both", train_studies=[other_study], bootstrap=0
    )
    client.force_login(researcher)
    page = client.get(
        reverse("modeling:compare", args=[imported_study.slug]), {"a": a.pk, "b": b.pk}
    ).content.decode()
    assert (
        '<th scope="row">trained on</th><td>this study (leave-one-out)</td>'
        f"<td>sim-b ({b.trained_on[0]['fingerprint'][:12]}) and this study (leave-one-out)</td>"
    ) in page
    assert 'id="compare-ml-tables"' in page
    accuracy = page.split('id="compare-accuracy"')[1].split("</table>")[0]
    assert accuracy.count("<tr>") == 1 + len(b.evaluation.to_dict()["models"])


@pytest.mark.django_db
def test_only_researchers_start_a_transfer_run(client, imported_study, other_study, annotator):
    data = {**RUN_FORM, "train_on": "other", "train_studies": ["sim-b"]}
    url = reverse("modeling:run_create", args=[imported_study.slug])
    response = client.post(url, data)
    assert response.status_code == 302 and "/accounts/login/" in response["Location"]
    client.force_login(annotator)
    assert client.post(url, data).status_code == 403
    assert not ModelRun.objects.exists()
