"""Fixtures of the modeling tests: a simulated data set in the engine's format, imported."""

import pytest

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study


@pytest.fixture(scope="session")
def engine_csvs(tmp_path_factory):
    """Write a paper-size simulated data set (4 x 4 utterances, 8 objects, 158 people).

    One annotator without noise gives one-hot linguistic statuses, which import losslessly
    as adjudicated gold.
    """
    study = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=158, seed=3)
    folder = tmp_path_factory.mktemp("engine-data")
    linguistic, responses = write_engine_csvs(study.linguistic, study.responses, folder)
    return linguistic, responses


@pytest.fixture
def imported_study(db, engine_csvs):
    """Create the study sim from the simulated data set through the import service."""
    from modeling.imports import engine_data_import

    linguistic, responses = engine_csvs
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    return study


@pytest.fixture
def finished_run(imported_study, researcher, _memoised_evaluations):
    """Return a finished run of the imported study (bootstrap small, evaluated once a session)."""
    from modeling.services.runs import model_run_create

    return model_run_create(study=imported_study, user=researcher, bootstrap=200)
