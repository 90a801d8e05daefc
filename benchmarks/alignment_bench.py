"""Forced alignment of the demo's four monologue recordings: accuracy, time, memory, mismatch.

Aligns each of the demo's recordings (studies/demo/ofai-tube/media/recordings, made by
scripts/make_demo_recordings.py) to its transcript and reports, per utterance, how far its
aligned start and end lie from where its file begins and its speech ends in the join
(target: every boundary within ±100 ms); the time of the four alignments together on one core
(target < 5 s) and the peak memory (target < 300 MB); then aligns every recording to every
other monologue's transcript, each of which must be caught (alignment fails or fits badly),
while no correct pair may be flagged.

    .venv/bin/python benchmarks/alignment_bench.py
"""

import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from make_demo_recordings import DEMO, RATE, join_utterances  # noqa: E402

from studies import aligner, media  # noqa: E402
from studies.pronunciations import pronunciations_of  # noqa: E402
from studies.transcript import tokenise  # noqa: E402

TOLERANCE = 0.1
TARGET_SECONDS = 5.0
TARGET_MB = 300
# A file's speech ends at its last sample louder than this (espeak-ng leaves silence after).
SILENCE = 0.01


def speech_end(samples: np.ndarray) -> float:
    loud = np.nonzero(np.abs(samples) > SILENCE)[0]
    return (loud[-1] + 1) / RATE if len(loud) else 0.0


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
    manifest = json.loads((DEMO / "study.json").read_text(encoding="utf-8"))
    monologues = manifest["monologues"]
    words = {
        m["slug"]: [t.text for u in m["utterances"] for t in tokenise(u["text"])]
        for m in monologues
    }
    recordings = {m["slug"]: media.decode_audio(DEMO / m["recording"]) for m in monologues}
    ok = True
    total = 0.0
    worst = 0.0
    results = {}
    for monologue in monologues:
        slug = monologue["slug"]
        started = time.perf_counter()
        result = aligner.align(recordings[slug], words[slug])
        total += time.perf_counter() - started
        results[slug] = result
        _, spans = join_utterances(DEMO, monologue)
        first = 0
        line = []
        for utterance, (begin, _end) in zip(monologue["utterances"], spans, strict=True):
            count = len(tokenise(utterance["text"]))
            timed = result.words[first : first + count]
            first += count
            samples = media.decode_audio(DEMO / utterance["audio"], rate=RATE)
            expected_end = begin + speech_end(samples)
            if timed[0] is None or timed[-1] is None:
                line.append("missing")
                ok = False
                continue
            errors = (timed[0].start - begin, timed[-1].end - expected_end)
            worst = max(worst, *map(abs, errors))
            line.append(f"{errors[0] * 1000:+.0f}/{errors[1] * 1000:+.0f} ms")
        print(f"{slug}: {result.found}/{len(words[slug])} words, beam {result.beam:g}, "
              f"start/end error per utterance: {', '.join(line)}")  # fmt: skip
    memory = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"four alignments: {total:.2f} s on one core (target < {TARGET_SECONDS} s); "
          f"peak RSS {memory:.0f} MB (target < {TARGET_MB} MB); worst boundary "
          f"{worst * 1000:.0f} ms (target ±{TOLERANCE * 1000:.0f} ms)")  # fmt: skip
    ok = ok and total < TARGET_SECONDS and memory < TARGET_MB and worst <= TOLERANCE

    caught = flagged = 0
    pairs = 0
    for recording in monologues:
        for transcript in monologues:
            audio, text = recordings[recording["slug"]], words[transcript["slug"]]
            try:
                result = aligner.align(audio, text)
                phones = [len(pronunciations_of(w, {})[0].split()) for w in text]
                problems = aligner.fit_problems(result, audio, phones)
            except aligner.AlignmentError:
                problems = ["failed"]
            if recording is transcript:
                flagged += bool(problems)
            else:
                pairs += 1
                caught += bool(problems)
    print(f"mismatch: {caught} of {pairs} wrong pairs caught; {flagged} of "
          f"{len(monologues)} correct pairs flagged")  # fmt: skip
    ok = ok and caught == pairs and flagged == 0
    print("all targets met" if ok else "TARGETS NOT MET")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
