"""Engine data sets of a study: the CSVs a run evaluates, exported and fingerprinted."""

import hashlib
from pathlib import Path

import pandas as pd

from modeling import selectors
from modeling.cue_data import CUES_NAME, run_cues
from modeling.engine.cli import training_fingerprint
from modeling.engine.io import (
    forms_csv,
    write_engine_csvs,
)
from modeling.models import ModelRun
from modeling.services.errors import ModelingError
from studies.models import Study

SOURCES = tuple(ModelRun.Source.values)


LINGUISTIC_NAME = "linguistic.csv"
RESPONSES_NAME = "responses.csv"
FORMS_NAME = "forms.csv"
# The form models leave one monologue out: with counted expressions in fewer monologues a run
# goes without them (the engine would refuse its forms.csv).
FORMS_MIN_MONOLOGUES = 2


def engine_data_export(*, study: Study, directory: Path, source: str = "gold") -> list[Path]:
    """Write the study's engine CSVs into directory with the engine's writers.

    linguistic.csv and responses.csv always; forms.csv when a run passes forms to the engine
    (counted expressions in at least two monologues) and cues.csv when the study has cues, so
    the folder evaluates as a run does.
    """
    if source not in SOURCES:
        raise ModelingError([f"source must be one of {', '.join(SOURCES)}, not {source!r}."])
    linguistic, responses = selectors.engine_tables(study=study, source=source)
    paths = write_engine_csvs(linguistic, responses, directory)
    forms = run_forms(study=study, source=source)
    if forms is not None:
        paths.append(Path(directory) / FORMS_NAME)
        paths[-1].write_text(forms, encoding="utf-8", newline="")
    cues = run_cues(study=study, linguistic=linguistic)
    if cues is not None:
        paths.append(Path(directory) / CUES_NAME)
        paths[-1].write_text(cues, encoding="utf-8", newline="")
    return paths


def forms_export(*, study: Study, source: str = "gold") -> str:
    """Return the study's forms.csv text, written by the engine's one writer."""
    if source not in SOURCES:
        raise ModelingError([f"source must be one of {', '.join(SOURCES)}, not {source!r}."])
    return forms_csv(selectors.forms_table(study=study, source=source))


def run_forms(*, study: Study, source: str) -> str | None:
    """Return the forms.csv a run of study passes to the engine, or None when it has too few."""
    forms = selectors.forms_table(study=study, source=source)
    if forms["monologue"].nunique() < FORMS_MIN_MONOLOGUES:
        return None
    return forms_csv(forms)


def data_fingerprint(
    linguistic_csv: bytes,
    responses_csv: bytes,
    forms_bytes: bytes | None = None,
    cues_bytes: bytes | None = None,
) -> str:
    """Return the sha256 of the engine CSVs (each length-prefixed, so their split counts).

    A run without forms has the fingerprint of its two CSVs alone, as before forms existed; a
    run's cues.csv comes after its name, so that it never reads as a forms.csv.
    """
    digest = hashlib.sha256()
    for data in (linguistic_csv, responses_csv, *(() if forms_bytes is None else (forms_bytes,))):
        digest.update(f"{len(data)}\n".encode())
        digest.update(data)
    if cues_bytes is not None:
        digest.update(f"{CUES_NAME} {len(cues_bytes)}\n".encode())
        digest.update(cues_bytes)
    return digest.hexdigest()


def _no_data_problems(
    linguistic: pd.DataFrame, responses: pd.DataFrame, *, name: str = "The study"
) -> list[str]:
    problems = []
    if len(linguistic) == 0:
        problems.append(
            f"{name} has no linguistic statuses yet: no annotator has submitted a monologue "
            "and nothing is adjudicated."
        )
    if len(responses) == 0:
        problems.append(f"{name} has no survey responses yet.")
    return problems


def _training_data(*, studies: list[Study], source: str, folder: Path) -> list[dict]:
    """Write each training study's engine CSVs under folder and return their records.

    Each record holds what the run keeps in trained_on (study, title and the fingerprints the
    command line gives the same files) and the paths the engine reads.
    """
    records, problems = [], []
    for other in studies:
        linguistic, responses = selectors.engine_tables(study=other, source=source)
        found = _no_data_problems(
            linguistic, responses, name=f"Study {other.slug}, chosen to train on,"
        )
        if found:
            problems += found
            continue
        ling_path, resp_path = write_engine_csvs(linguistic, responses, folder / other.slug)
        records.append(
            {
                "study": other.slug,
                "title": other.title,
                **training_fingerprints(ling_path.read_bytes(), resp_path.read_bytes()),
                "paths": (ling_path, resp_path),
            }
        )
    if problems:
        raise ModelingError(problems)
    return records


def training_fingerprints(linguistic_csv: bytes, responses_csv: bytes) -> dict[str, str]:
    """Return a training set's fingerprints as the engine's command line computes them."""
    linguistic_sha256 = hashlib.sha256(linguistic_csv).hexdigest()
    responses_sha256 = hashlib.sha256(responses_csv).hexdigest()
    return {
        "fingerprint": training_fingerprint(linguistic_sha256, responses_sha256),
        "linguistic_sha256": linguistic_sha256,
        "responses_sha256": responses_sha256,
    }
