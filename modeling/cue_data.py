"""A study's cues as the engine reads them: cues.csv from the cue annotations, when it has any."""

import pandas as pd

from annotator.cue_selectors import cue_rows, cue_table
from modeling.engine.cues import CUES_COLUMNS
from modeling.engine.io import cues_csv
from studies.models import Study

CUES_NAME = "cues.csv"


def study_has_cues(*, study: Study) -> bool:
    """Return whether a cue source that step 22 counts (an import, a submission) marked a cue."""
    return bool(cue_rows(study=study))


def cues_table(*, study: Study, linguistic: pd.DataFrame) -> pd.DataFrame | None:
    """Return cues.csv's rows for the monologues and steps of linguistic, or None without cues.

    Without a counted cue the study has no cues (every cue would be "none"); a monologue
    whose steps differ from the linguistic table's (an imported table of other steps) leaves the
    run without cues rather than failing it.
    """
    if len(linguistic) == 0 or not study_has_cues(study=study):
        return None
    frame = pd.DataFrame(cue_table(study=study), columns=list(CUES_COLUMNS))
    keys = ["monologue", "utterance", "object"]
    wanted = linguistic[keys].astype({"monologue": str, "utterance": int, "object": str})
    kept = wanted.merge(frame, on=keys, how="left")
    if kept[list(CUES_COLUMNS[3:])].isna().any(axis=None):
        return None
    return kept[list(CUES_COLUMNS)]


def run_cues(*, study: Study, linguistic: pd.DataFrame) -> str | None:
    """Return the cues.csv a run of study passes to the engine, or None when it has no cues."""
    table = cues_table(study=study, linguistic=linguistic)
    return None if table is None else cues_csv(table)
