"""Generate the demo studies' simulated crowds (survey/demo_responses*.csv) from their annotations.

Each crowd is drawn once by the engine's simulator from the linguistic table of the study's
hand-made demo annotations (annotator/demo_annotations*.json) and committed, so the survey app
loads a fixed file and never depends on the annotator app. A study with simulated cue tiers
(annotator/demo_cues_*.json) gets a crowd that reacts to them. Run from the project folder:

    .venv/bin/python scripts/make_demo_responses.py
"""

import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from annotator.demo_cues import DEMO_CUE_FILES, demo_cue_intervals, demo_cues  # noqa: E402
from annotator.suggester import span_offsets  # noqa: E402
from modeling.engine.cells import frame_csv  # noqa: E402
from modeling.engine.cues import CUES_COLUMNS, CueInterval, cue_distributions  # noqa: E402
from modeling.engine.linguistic import linguistic_from_mentions, linguistic_from_steps  # noqa: E402
from modeling.engine.simulate import simulate_responses  # noqa: E402

BUNDLE = ROOT / "studies" / "demo" / "ofai-tube" / "study.json"
ANNOTATIONS = ROOT / "annotator" / "demo_annotations.json"
OUT = ROOT / "survey" / "demo_responses.csv"
RECRUITED = 160  # the paper's Task 3 recruited 160 participants ...
EXCLUDED = 2  # ... and excluded 2 who failed the attention check.
FIRST_SEED = 2020
# How strongly a demo crowd reacts to its study's cues (0 ignores them, 1 follows CUE_ROWS).
CUE_STRENGTH = 0.8
# slug: (bundle, annotations, output, recruited, excluded, first seed)
DEMOS = {
    "ofai-tube": (BUNDLE, ANNOTATIONS, OUT, RECRUITED, EXCLUDED, FIRST_SEED),
    # Smaller: about ten per cell of its 3 monologues x 3 or 4 steps (a probe point inside
    # the first utterance of m1), one excluded.
    "tea-kitchen": (
        ROOT / "studies" / "demo" / "tea-kitchen" / "study.json",
        ROOT / "annotator" / "demo_annotations_tea-kitchen.json",
        ROOT / "survey" / "demo_responses_tea-kitchen.csv",
        100,
        1,
        2026,
    ),
}


def demo_linguistic(slug: str = "ofai-tube") -> pd.DataFrame:
    """Return the linguistic table of a demo study's annotations (every annotator submitted all).

    Where the bundle places probe points inside utterances, its rows are the steps.
    """
    bundle, annotations = DEMOS[slug][:2]
    study = json.loads(bundle.read_text(encoding="utf-8"))
    objects = [o["slug"] for o in study["objects"]]
    texts = {
        (m["slug"], u["order"]): u["text"] for m in study["monologues"] for u in m["utterances"]
    }
    lengths = {m["slug"]: len(m["utterances"]) for m in study["monologues"]}
    steps = []
    for m in study["monologues"]:
        for u in m["utterances"]:
            for end in [*u.get("probe_points", []), len(u["text"])]:
                steps.append((m["slug"], u["order"], len(steps) + 1, end))
    annotators = json.loads(annotations.read_text(encoding="utf-8"))["annotators"]
    mentions, utterances = [], []
    for annotator, per_monologue in annotators.items():
        for monologue, per_utterance in per_monologue.items():
            for utterance in range(1, lengths[monologue] + 1):
                utterances.append((monologue, utterance, annotator))
                for mention in per_utterance.get(str(utterance), []):
                    start, end = span_offsets(
                        texts[(monologue, utterance)],
                        mention["text"],
                        mention.get("occurrence", 1),
                    )
                    mentions.append(
                        (
                            monologue,
                            utterance,
                            annotator,
                            mention["objects"],
                            mention.get("topic", False),
                            start,
                            end,
                        )
                    )
    columns = ["monologue", "utterance", "annotator", "objects", "topic", "start", "end"]
    mentions = pd.DataFrame(mentions, columns=columns)
    utterances = pd.DataFrame(utterances, columns=["monologue", "utterance", "annotator"])
    if any(u.get("probe_points") for m in study["monologues"] for u in m["utterances"]):
        # Steps restart per monologue, as the engine numbers a monologue's utterances.
        frame = pd.DataFrame(steps, columns=["monologue", "utterance", "step", "end"])
        frame["step"] = frame.groupby("monologue").cumcount() + 1
        return linguistic_from_steps(mentions, utterances, objects, frame)
    return linguistic_from_mentions(mentions, utterances, objects)


def demo_cue_table(slug: str, linguistic: pd.DataFrame) -> pd.DataFrame | None:
    """Return the cues.csv table of a demo study's simulated tiers, or None without tiers.

    Each step is laid out as one second, so that step 22 sees the cues the seeded study's
    aligned recording will (every cue lies inside its step).
    """
    if slug not in DEMO_CUE_FILES:
        return None
    objects = sorted(linguistic["object"].unique())
    lengths = linguistic.groupby("monologue")["utterance"].max().to_dict()
    rows = []
    for monologue, tier_set in demo_cues(slug).items():
        bounds = [(float(t), float(t + 1)) for t in range(lengths[monologue])]
        intervals = [
            CueInterval("tiers", obj, kind, start, end)
            for kind, obj, start, end in demo_cue_intervals(tier_set["tiers"], bounds)
        ]
        found = cue_distributions(intervals, annotators=["tiers"], objects=objects, steps=bounds)
        rows += [(monologue, t, obj, *p) for (t, obj), p in sorted(found.items())]
    return pd.DataFrame(rows, columns=list(CUES_COLUMNS))


def demo_crowd(slug: str = "ofai-tube") -> tuple[pd.DataFrame, int]:
    """Return a simulated crowd and its seed: the first with the wanted number of failures."""
    recruited, excluded, first_seed = DEMOS[slug][3:]
    linguistic = demo_linguistic(slug)
    cues = demo_cue_table(slug, linguistic)
    reacting = {} if cues is None else {"cues": cues, "cue_strength": CUE_STRENGTH}
    for seed in range(first_seed, first_seed + 1000):
        crowd = simulate_responses(linguistic, n_participants=recruited, seed=seed, **reacting)
        if int((~crowd["attention_passed"]).sum()) == excluded:
            return crowd, seed
    raise SystemExit("no seed gave exactly the wanted number of attention failures")


def main() -> None:
    for slug, (_, _, out, _, excluded, _) in DEMOS.items():
        crowd, seed = demo_crowd(slug)
        crowd["attention_passed"] = crowd["attention_passed"].map({True: "true", False: "false"})
        out.write_text(frame_csv(crowd), encoding="utf-8", newline="")
        print(
            f"Wrote {len(crowd)} simulated participants of {slug} (seed {seed}, "
            f"{excluded} excluded) to {out}."
        )


if __name__ == "__main__":
    main()
