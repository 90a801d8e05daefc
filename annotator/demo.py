"""Demo annotations: three annotators' hand-made, submitted mentions of the demo monologues.

A demo study with simulated gaze and gesture tiers (annotator/demo_cues_*.json) gets them as one
imported cue source per monologue.
"""

import json
from pathlib import Path
from typing import Any, TextIO

from django.contrib.auth import get_user_model
from django.db import transaction
from django.utils import timezone

from annotator import services
from annotator.cue_selectors import step_bounds
from annotator.cues import cue_kinds_ensure
from annotator.demo_cues import DEMO_CUE_FILES, demo_cue_intervals, demo_cues
from annotator.models import Cue, CueSource, MentionAction, Submission
from annotator.suggester import span_offsets
from studies.demo_seeders import demo_seeder
from studies.models import Study

DEMO_FILE = Path(__file__).resolve().parent / "demo_annotations.json"
# Hand-made annotations of each demo study, by study slug.
DEMO_FILES = {
    "ofai-tube": DEMO_FILE,
    "tea-kitchen": DEMO_FILE.with_name("demo_annotations_tea-kitchen.json"),
}


def demo_annotations(slug: str = "ofai-tube") -> dict[str, Any]:
    """Return a demo study's annotations as {annotator: {monologue: {utterance: [mention]}}}."""
    return json.loads(DEMO_FILES[slug].read_text(encoding="utf-8"))["annotators"]


@demo_seeder
@transaction.atomic
def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Create the demo annotators' mentions and submissions unless they already exist."""
    if study.slug not in DEMO_FILES:
        stdout.write(f"No demo annotations for {study.slug}.")
        return
    users = get_user_model().objects
    monologues = {m.slug: m for m in study.monologues.prefetch_related("utterances")}
    objects = {o.slug: o.id for o in study.scene_objects.all()}
    created = 0
    for username, per_monologue in demo_annotations(study.slug).items():
        annotator = users.filter(username=username).first()
        if annotator is None:
            stdout.write(f"No user {username}: its demo annotations were skipped.")
            continue
        for slug, per_utterance in per_monologue.items():
            monologue = monologues[slug]
            if Submission.objects.filter(annotator=annotator, monologue=monologue).exists():
                continue
            created += demo_mentions_create(
                annotator=annotator, monologue=monologue, mentions=per_utterance, objects=objects
            )
            services.submission_submit(annotator=annotator, monologue=monologue)
            # The demo is a starting point, not a history to undo after a reopen.
            MentionAction.objects.filter(annotator=annotator, monologue=monologue).delete()
    stdout.write(f"Demo annotations: {created} mentions created.")
    if study.slug in DEMO_CUE_FILES:
        seed_demo_cues(study=study, stdout=stdout)


@transaction.atomic
def seed_demo_cues(*, study: Study, stdout: TextIO) -> None:
    """Import the demo's simulated cue tiers, one source per monologue, unless already there."""
    kinds = {kind.name: kind for kind in cue_kinds_ensure(study=study)}
    objects = {o.slug: o for o in study.scene_objects.all()}
    monologues = {m.slug: m for m in study.monologues.select_related("recording")}
    created = 0
    for slug, tier_set in demo_cues(study.slug).items():
        monologue = monologues[slug]
        if CueSource.objects.filter(monologue=monologue, imported_name=tier_set["file"]).exists():
            continue
        # Placed by the step bounds of the aligned recording: without word times, no cues.
        intervals = demo_cue_intervals(tier_set["tiers"], step_bounds(monologue=monologue))
        if not intervals:
            stdout.write(f"No demo cues for {slug}: its recording is not aligned.")
            continue
        source = CueSource.objects.create(
            monologue=monologue, imported_name=tier_set["file"], imported_at=timezone.now()
        )
        Cue.objects.bulk_create(
            Cue(
                source=source,
                kind=kinds[kind],
                scene_object=objects[obj],
                start_seconds=start,
                end_seconds=end,
            )
            for kind, obj, start, end in intervals
        )
        created += len(intervals)
    stdout.write(f"Demo cues: {created} gaze and gesture intervals imported.")


def demo_mentions_create(
    *, annotator, monologue, mentions: dict[str, list[dict]], objects: dict[str, int]
) -> int:
    """Create one annotator's demo mentions of one monologue; return how many."""
    utterances = {u.order: u for u in monologue.utterances.all()}
    created = 0
    for order, listed in mentions.items():
        utterance = utterances[int(order)]
        for mention in listed:
            start, end = span_offsets(utterance.text, mention["text"], mention.get("occurrence", 1))
            services.mention_create(
                annotator=annotator,
                utterance=utterance,
                start=start,
                end=end,
                text=mention["text"],
                object_ids=[objects[o] for o in mention["objects"]],
                is_topic=mention.get("topic", False),
            )
            created += 1
    return created
