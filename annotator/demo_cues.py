"""The demo's simulated cue tiers: intervals placed inside steps, read without Django."""

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

# Simulated gaze and gesture tiers of each demo study that has them, by study slug.
DEMO_CUE_FILES = {
    "tea-kitchen": Path(__file__).resolve().parent / "demo_cues_tea-kitchen.json",
}


def demo_cues(slug: str) -> dict[str, Any]:
    """Return a demo study's tiers as {monologue: {"file": name, "tiers": {kind: [cue]}}}."""
    return json.loads(DEMO_CUE_FILES[slug].read_text(encoding="utf-8"))["monologues"]


def demo_cue_intervals(
    tiers: dict[str, list[dict]], bounds: Sequence[tuple[float, float]]
) -> list[tuple[str, str, float, float]]:
    """Return one monologue's tiers as (kind, object, start, end) in seconds, by its step bounds.

    A cue is given as shares (from, to) of its step's time; a cue of a step without time (its
    words not timed yet) or beyond the monologue's steps is left out.
    """
    intervals = []
    for kind, cues in tiers.items():
        for cue in cues:
            if not 1 <= cue["step"] <= len(bounds):
                continue
            start, end = bounds[cue["step"] - 1]
            begin = start + cue["from"] * (end - start)
            finish = start + cue["to"] * (end - start)
            if finish > begin:
                intervals.append((kind, cue["object"], round(begin, 3), round(finish, 3)))
    return sorted(intervals, key=lambda i: (i[2], i[3], i[0], i[1]))
