"""Make the demo's recordings: each monologue's utterance audio joined with pauses, as M4A.

    .venv/bin/python scripts/make_demo_recordings.py [studies/demo/ofai-tube]

Writes media/recordings/<monologue>.m4a into the bundle and names them in its study.json. The
benchmark benchmarks/alignment_bench.py joins the same files the same way (join_utterances) to
know where each utterance begins and ends.
"""

import json
import sys
import tempfile
import wave
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from studies import media  # noqa: E402

RATE = 16000
PAUSE_SECONDS = 0.6
BIT_RATE = 48_000
DEMO = ROOT / "studies" / "demo" / "ofai-tube"


def join_utterances(
    bundle: Path, monologue: dict, pause: float = PAUSE_SECONDS
) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """Return a monologue's utterance audio joined with pauses, and where each file lies in it."""
    parts, spans, position = [], [], 0
    gap = np.zeros(round(pause * RATE), dtype=np.float32)
    for number, utterance in enumerate(monologue["utterances"]):
        samples = media.decode_audio(bundle / utterance["audio"], rate=RATE)
        if number:
            parts.append(gap)
            position += len(gap)
        spans.append((position / RATE, (position + len(samples)) / RATE))
        parts.append(samples)
        position += len(samples)
    return np.concatenate(parts), spans


def wav_write(path: Path, samples: np.ndarray) -> None:
    """Write mono float samples as 16-bit WAV at RATE."""
    with wave.open(str(path), "wb") as sink:
        sink.setnchannels(1)
        sink.setsampwidth(2)
        sink.setframerate(RATE)
        sink.writeframes((np.clip(samples, -1, 1) * 32767).astype("<i2").tobytes())


def main(bundle: Path) -> None:
    manifest_path = bundle / "study.json"
    manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    folder = bundle / "media" / "recordings"
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as temporary:
        for monologue in manifest["monologues"]:
            samples, _ = join_utterances(bundle, monologue)
            source = Path(temporary) / f"{monologue['slug']}.wav"
            wav_write(source, samples)
            target = folder / f"{monologue['slug']}.m4a"
            info = media.aac_rendition(source, target, bit_rate=BIT_RATE)
            monologue["recording"] = f"media/recordings/{target.name}"
            print(
                f"{target.relative_to(bundle)}: {info.duration:.2f} s, {target.stat().st_size} bytes"
            )
    manifest_path.write_text(
        json.dumps(manifest, indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
    )


if __name__ == "__main__":
    main(Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else DEMO)
