"""Demo annotations: three annotators' hand-made, submitted mentions of the demo monologues."""

import json
from pathlib import Path
from typing import Any, TextIO

from django.contrib.auth import get_user_model
from django.db import transaction

from annotator import services
from annotator.models import MentionAction, Submission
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
