"""CSV exports of a study's survey data: wide per participant, long events, responses.csv."""

import csv
from typing import TextIO

from studies.models import Study
from survey.selectors import (
    EVENT_COLUMNS,
    RESPONSES_COLUMNS,
    WIDE_COLUMNS,
    events_long,
    participants_wide,
    responses_rows,
)

KINDS = {
    "participants": "participants.csv",
    "events": "events.csv",
    "responses": "responses.csv",
}


def _cell(value) -> str | int | float:
    if value is True:
        return "true"
    if value is False:
        return "false"
    return value


def write(*, kind: str, study: Study, stream: TextIO) -> int:
    """Write the export kind of study as CSV to stream; return the number of rows."""
    if kind == "participants":
        columns, rows = WIDE_COLUMNS, participants_wide(study=study)
    elif kind == "events":
        columns, rows = EVENT_COLUMNS, events_long(study=study)
    elif kind == "responses":
        columns, rows = RESPONSES_COLUMNS, responses_rows(study=study)
    else:
        raise ValueError(f"unknown export {kind!r}; choose one of {', '.join(KINDS)}")
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(columns)
    n = 0
    for row in rows:
        writer.writerow([_cell(row[column]) for column in columns])
        n += 1
    return n
