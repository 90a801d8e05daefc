"""Demo survey data: the engine's simulated crowd of 160 (2 excluded) as real participant rows."""

from pathlib import Path
from typing import TextIO

from django.db import transaction

from modeling.engine.cells import read_dicts
from studies.models import Study
from survey.models import Participant
from survey.services import cells_sync, participants_import, survey_settings_ensure

DEMO_RESPONSES = Path(__file__).resolve().parent / "demo_responses.csv"


def demo_rows() -> list[dict[str, str]]:
    """Return the committed simulated crowd (made by scripts/make_demo_responses.py)."""
    with DEMO_RESPONSES.open(newline="", encoding="utf-8") as stream:
        return read_dicts(stream)


@transaction.atomic
def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Store the simulated participants of the demo study unless they are already there."""
    settings = survey_settings_ensure(study=study)
    cells = cells_sync(study=study)
    if Participant.objects.filter(study=study, is_simulated=True).exists():
        stdout.write("Demo survey: the simulated participants are already there.")
        return
    rows = demo_rows()
    # 160 recruited over 16 cells: ten per cell, as in the paper's Task 3.
    target = max(1, len(rows) // max(1, len(cells)))
    if settings.target_per_cell != target:
        settings.target_per_cell = target
        settings.save(update_fields=["target_per_cell"])
    stored = participants_import(study=study, rows=rows, simulated=True)
    excluded = sum(1 for row in rows if row["attention_passed"] == "false")
    stdout.write(
        f"Demo survey: {stored} simulated participants over {len(cells)} cells "
        f"({stored - excluded} valid, {excluded} excluded)."
    )
