"""What the modeling commands share: the linguistic source option."""

from argparse import ArgumentParser

from modeling.services.data import SOURCES


def source_argument_add(parser: ArgumentParser) -> None:
    """Add --source, the linguistic statuses a command reads (default: the study's own)."""
    parser.add_argument(
        "--source",
        choices=SOURCES,
        help=(
            "Linguistic statuses: gold where adjudicated else the mean (gold), the mean, or "
            "the imported table (imported); the default is imported for a study that has "
            "one, else gold."
        ),
    )
