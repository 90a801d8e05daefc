"""Demo survey data: the engine's simulated crowd of 160 (2 excluded) as real participant rows."""

from pathlib import Path
from typing import TextIO

from django.db import transaction

from modeling.engine.io import read_responses
from studies.demo_seeders import demo_seeder
from studies.models import Study
from survey.models import Participant
from survey.services.cells import cells_sync
from survey.services.imports import participants_import
from survey.services.screening import screen_stimuli_ensure
from survey.services.settings import survey_settings_ensure

DEMO_RESPONSES = Path(__file__).resolve().parent / "demo_responses.csv"
# The simulated crowd of each demo study, by study slug.
DEMO_FILES = {
    "ofai-tube": DEMO_RESPONSES,
    "tea-kitchen": DEMO_RESPONSES.with_name("demo_responses_tea-kitchen.csv"),
}

# The demo studies are live at once, so Prolific participants need codes to be sent back with.
DEMO_PROLIFIC_CODES = {
    "prolific_code_valid": "DEMOVALID",
    "prolific_code_excluded": "DEMOEXCLUDED",
    "prolific_code_technical": "DEMOTECHNICAL",
}


def demo_rows(slug: str = "ofai-tube") -> list[dict[str, str]]:
    """Return a demo study's committed simulated crowd (made by scripts/make_demo_responses.py)."""
    return read_responses(DEMO_FILES[slug]).to_dict("records")


@demo_seeder
@transaction.atomic
def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Store the simulated participants of a demo study unless they are already there."""
    if study.slug not in DEMO_FILES:
        stdout.write(f"Demo survey: no simulated crowd for {study.slug}.")
        return
    settings = survey_settings_ensure(study=study)
    # Codes a researcher has set are kept; only missing ones are filled in.
    missing = [field for field in DEMO_PROLIFIC_CODES if not getattr(settings, field)]
    for field in missing:
        setattr(settings, field, DEMO_PROLIFIC_CODES[field])
    if missing:
        settings.save(update_fields=missing)
    cells = cells_sync(study=study)
    # A demo whose headphone screening a researcher switched on gets its sounds at seed time.
    made = screen_stimuli_ensure(study=study)
    if made:
        stdout.write(f"Demo survey: {made} headphone-screening sounds made.")
    if Participant.objects.filter(study=study, is_simulated=True).exists():
        stdout.write("Demo survey: the simulated participants are already there.")
        return
    rows = demo_rows(study.slug)
    # ofai-tube: 160 recruited over 16 cells, ten per cell as in the paper's Task 3.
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
