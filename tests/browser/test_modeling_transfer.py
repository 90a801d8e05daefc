"""A researcher trains on another study from the run form and reads what the report says."""

import pytest

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ModelRun


def _import(slug: str, folder, **shape) -> None:
    from modeling.imports import engine_data_import

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, **shape)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, folder)
    engine_data_import(
        slug=slug,
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )


@pytest.mark.django_db(transaction=True)
def test_researcher_trains_on_another_study_and_sees_it_in_the_report(page, login, tmp_path):
    from tests.factories import ResearcherFactory

    _import("sim", tmp_path / "sim", n_monologues=3, n_utterances=3, n_objects=6, seed=5)
    _import(
        "sim-b",
        tmp_path / "sim-b",
        n_monologues=3,
        n_utterances=3,
        n_objects=5,
        n_participants=90,
        seed=11,
    )
    researcher = ResearcherFactory()
    page.set_default_timeout(60_000)  # two model runs' worth of work on a shared machine
    login(researcher.username)
    page.goto("/modeling/sim/")
    studies = page.locator("[data-train-studies]")
    # The choice of studies appears only once the run trains on other studies.
    assert not studies.is_visible()
    page.check("input[name=train_on][value=other]")
    assert studies.is_visible()
    page.select_option("#id_train_studies", ["sim-b"])
    page.fill("#id_bootstrap", "0")
    # Training and evaluating every CSF (csf_ml refitted per fold) takes a while on a busy
    # machine: the report is awaited, not the navigation the click starts.
    page.click("button:has-text('Train and evaluate')", no_wait_after=True)
    page.wait_for_selector("#trained-on", timeout=120_000)
    run = ModelRun.objects.get()
    assert run.train_on == "other" and run.trained_on[0]["study"] == "sim-b"
    head = page.inner_text("#trained-on")
    assert head.startswith("Trained on: study Imported data set sim-b (sim-b, fingerprint ")
    assert run.trained_on[0]["fingerprint"][:16] in head and "tested on this study" in head
    models = page.locator("#accuracy-table tbody tr").evaluate_all(
        "rows => rows.map(r => r.dataset.model)"
    )
    # Trained on other studies only: their models and the baselines; the leave-one-out ones on
    # this study stay in evaluation.json.
    assert models == [m for m in run.evaluation.to_dict()["models"] if not m.endswith("_loo")]
    assert "csf_ml" in models and "csf_ml_loo" in run.evaluation.to_dict()["models"]
    assert page.locator("#ml-table").is_visible()
