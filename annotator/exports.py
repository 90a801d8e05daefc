"""The annotator app's exports: annotations.csv, linguistic.csv, cues.csv, the raw cue
intervals and the agreement JSON."""

import json
from typing import Any, TextIO

import pandas as pd

from annotator import cue_agreement, cue_selectors, selectors
from modeling.engine.cells import write_rows
from modeling.engine.cues import CUES_COLUMNS
from modeling.engine.io import cues_csv, linguistic_csv
from studies.models import Study

CUE_INTERVAL_COLUMNS = ["monologue", "source", "kind", "counts_as", "object", "start", "end"]

ANNOTATION_COLUMNS = [
    "monologue",
    "utterance",
    "annotator",
    "start",
    "end",
    "text",
    "objects",
    "topic",
    "unsure",
    "note",
    "suggested",
]


def write_annotations_csv(*, study: Study, out: TextIO) -> int:
    """Write one row per submitted mention (objects joined by ';'); return the row count.

    start and end count code points of the utterance's text, as Python's str does (an emoji
    such as 👍 is one), so that text == utterance_text[start:end]. Text cells that a
    spreadsheet would run (a span such as "=cmd") are neutralised. unsure and note are the
    annotator's own flag and remark on the mention (note may be empty).
    """
    rows = selectors.annotation_rows(study=study)
    return write_rows(
        out,
        ANNOTATION_COLUMNS,
        (
            [
                row["monologue"],
                row["utterance"],
                row["annotator"],
                row["start"],
                row["end"],
                row["text"],
                ";".join(row["objects"]),
                "true" if row["topic"] else "false",
                "true" if row["unsure"] else "false",
                row["note"],
                "true" if row["suggested"] else "false",
            ]
            for row in rows
        ),
    )


def write_linguistic_csv(*, study: Study, out: TextIO, source: str = "mean") -> int:
    """Write the engine's linguistic.csv of study with the engine's one writer; return the rows."""
    table = selectors.linguistic_table(study=study, source=source)
    out.write(linguistic_csv(table))
    return len(table)


def write_cues_csv(*, study: Study, out: TextIO, source: str = "mean") -> int:
    """Write the engine's cues.csv of study (p_C per monologue x step x object); return the rows.

    Written with the engine's one writer of the format, numbers at full precision;
    with source "gold", a researcher's decision replaces the cue annotators' mean, one-hot.
    """
    if source not in selectors.LINGUISTIC_SOURCES:
        raise ValueError(f"source must be 'mean' or 'gold', not {source!r}")
    rows = cue_selectors.cue_table(study=study)
    if source == "gold":
        rows = cue_agreement.cue_rows_decided(rows, cue_agreement.cue_adjudications(study=study))
    table = pd.DataFrame(rows, columns=list(CUES_COLUMNS))
    out.write(cues_csv(table))
    return len(table)


def write_cue_intervals_csv(*, study: Study, out: TextIO) -> int:
    """Write one row per interval of the counting cue sources; return the row count.

    source is the annotator's username or the imported file's name with its number; kind is
    the study's name of the kind, counts_as what the engine sees. Text cells that a
    spreadsheet would run are neutralised.
    """
    return write_rows(
        out,
        CUE_INTERVAL_COLUMNS,
        (
            [row.monologue, row.source, row.kind, row.counts_as, row.object, row.start, row.end]
            for row in cue_selectors.cue_rows(study=study)
        ),
    )


def agreement_document(*, study: Study) -> dict[str, Any]:
    """Return the agreement figures of study as a JSON-safe document."""
    return {
        "schema": "givenness.agreement/1",
        "study": study.slug,
        "annotators": selectors.submitted_annotators(study=study),
        **selectors.agreement_summary(study=study),
        "suggestions": selectors.suggestion_priming(study=study),
        "cues": cue_agreement.cue_agreement_summary(study=study),
    }


def write_agreement_json(*, study: Study, out: TextIO) -> None:
    """Write the agreement document of study as indented JSON."""
    json.dump(agreement_document(study=study), out, indent=2, default=float)
    out.write("\n")
