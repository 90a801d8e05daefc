"""Generate the demo's simulated crowd, survey/demo_responses.csv, from the demo annotations.

The crowd is drawn once by the engine's simulator from the linguistic table of the hand-made
demo annotations (annotator/demo_annotations.json) and committed, so the survey app loads a
fixed file and never depends on the annotator app. Run from the project folder:

    .venv/bin/python scripts/make_demo_responses.py
"""

import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from modeling.engine.cells import frame_csv  # noqa: E402
from modeling.engine.linguistic import linguistic_from_mentions  # noqa: E402
from modeling.engine.simulate import simulate_responses  # noqa: E402

BUNDLE = ROOT / "studies" / "demo" / "ofai-tube" / "study.json"
ANNOTATIONS = ROOT / "annotator" / "demo_annotations.json"
OUT = ROOT / "survey" / "demo_responses.csv"
RECRUITED = 160  # the paper's Task 3 recruited 160 participants ...
EXCLUDED = 2  # ... and excluded 2 who failed the attention check.
FIRST_SEED = 2020


def demo_linguistic() -> pd.DataFrame:
    """Return the linguistic table of the demo annotations (every annotator submitted all)."""
    study = json.loads(BUNDLE.read_text(encoding="utf-8"))
    objects = [o["slug"] for o in study["objects"]]
    lengths = {m["slug"]: len(m["utterances"]) for m in study["monologues"]}
    annotators = json.loads(ANNOTATIONS.read_text(encoding="utf-8"))["annotators"]
    mentions, utterances = [], []
    for annotator, per_monologue in annotators.items():
        for monologue, per_utterance in per_monologue.items():
            for utterance in range(1, lengths[monologue] + 1):
                utterances.append((monologue, utterance, annotator))
                for mention in per_utterance.get(str(utterance), []):
                    mentions.append(
                        (
                            monologue,
                            utterance,
                            annotator,
                            mention["objects"],
                            mention.get("topic", False),
                        )
                    )
    return linguistic_from_mentions(
        pd.DataFrame(mentions, columns=["monologue", "utterance", "annotator", "objects", "topic"]),
        pd.DataFrame(utterances, columns=["monologue", "utterance", "annotator"]),
        objects,
    )


def demo_crowd() -> tuple[pd.DataFrame, int]:
    """Return the simulated crowd and its seed: the first with the paper's number of failures."""
    linguistic = demo_linguistic()
    for seed in range(FIRST_SEED, FIRST_SEED + 1000):
        crowd = simulate_responses(linguistic, n_participants=RECRUITED, seed=seed)
        if int((~crowd["attention_passed"]).sum()) == EXCLUDED:
            return crowd, seed
    raise SystemExit("no seed gave exactly the wanted number of attention failures")


def main() -> None:
    crowd, seed = demo_crowd()
    crowd["attention_passed"] = crowd["attention_passed"].map({True: "true", False: "false"})
    OUT.write_text(frame_csv(crowd), encoding="utf-8", newline="")
    print(f"Wrote {len(crowd)} simulated participants (seed {seed}, {EXCLUDED} excluded) to {OUT}.")


if __name__ == "__main__":
    main()
