"""Write a study's annotations.csv, linguistic.csv, cues.csv, cue_intervals.csv and
agreement.json into a folder."""

from pathlib import Path

from django.core.management.base import BaseCommand

from annotator import exports, selectors
from studies.commands import study_or_error


class Command(BaseCommand):
    help = (
        "Write annotations.csv (one row per submitted mention), linguistic.csv (the engine's "
        "utterance x object N/M/T table), cues.csv (the engine's step x object cue table), "
        "cue_intervals.csv (every submitted cue interval) and agreement.json of study SLUG "
        "into DIR."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug")
        parser.add_argument("directory", type=Path)
        parser.add_argument(
            "--source",
            choices=selectors.LINGUISTIC_SOURCES,
            default="gold",
            help="linguistic.csv and cues.csv from the annotators' mean only, or with "
            "adjudicated gold and cue decisions replacing it where set (default).",
        )

    def handle(self, *args, slug, directory, source, **options):
        study = study_or_error(slug)
        directory.mkdir(parents=True, exist_ok=True)
        with open(directory / "annotations.csv", "w", encoding="utf-8", newline="") as out:
            n_mentions = exports.write_annotations_csv(study=study, out=out)
        with open(directory / "linguistic.csv", "w", encoding="utf-8", newline="") as out:
            n_rows = exports.write_linguistic_csv(study=study, out=out, source=source)
        with open(directory / "cues.csv", "w", encoding="utf-8", newline="") as out:
            n_cue_rows = exports.write_cues_csv(study=study, out=out, source=source)
        with open(directory / "cue_intervals.csv", "w", encoding="utf-8", newline="") as out:
            n_intervals = exports.write_cue_intervals_csv(study=study, out=out)
        with open(directory / "agreement.json", "w", encoding="utf-8") as out:
            exports.write_agreement_json(study=study, out=out)
        self.stdout.write(
            f"Wrote {n_mentions} mentions, {n_rows} linguistic rows ({source}), {n_cue_rows} "
            f"cue rows, {n_intervals} cue intervals and the agreement figures to {directory}."
        )
