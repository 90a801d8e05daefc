"""CSV exports of a study's survey data: wide per participant, long events, responses, ratings."""

from typing import TextIO

from modeling.engine.cells import write_rows
from modeling.engine.io import responses_csv
from studies.models import Study
from survey.rating_selectors import RATINGS_COLUMNS, ratings_rows
from survey.selectors.exports import (
    EVENT_COLUMNS,
    events_long,
    participants_columns,
    participants_wide,
    responses_table,
)

KINDS = {
    "participants": "participants.csv",
    "events": "events.csv",
    "responses": "responses.csv",
    "ratings": "ratings.csv",
}


def _cell(value) -> str | int | float:
    if value is True:
        return "true"
    if value is False:
        return "false"
    return value


def write(*, kind: str, study: Study, stream: TextIO) -> int:
    """Write the export kind of study as CSV to stream; return the number of rows.

    Text cells a spreadsheet would run (a demographics answer or an imported id beginning with
    "=", "+", "-", "@", tab or CR) get an apostrophe in front (modeling.engine.cells).
    """
    if kind == "participants":
        columns, rows = participants_columns(study=study), participants_wide(study=study)
    elif kind == "events":
        columns, rows = EVENT_COLUMNS, events_long(study=study)
    elif kind == "ratings":
        columns, rows = RATINGS_COLUMNS, ratings_rows(study=study)
    elif kind == "responses":
        # The engine's one writer of responses.csv, so this file equals export_engine_data's.
        table = responses_table(study=study)
        stream.write(responses_csv(table))
        return len(table)
    else:
        raise ValueError(f"unknown export {kind!r}; choose one of {', '.join(KINDS)}")
    return write_rows(
        stream,
        columns,
        # A participant who took no headphone test has none of its columns.
        ([_cell(row.get(column, "")) for column in columns] for row in rows),
    )
