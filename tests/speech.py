"""Real speech for the tests, spoken by espeak-ng at test time and joined with pauses."""

import shutil
import subprocess
import wave
from pathlib import Path

import pytest

RATE = 22050  # espeak-ng's own output rate
# The US-English voice, as the aligner's acoustic model; espeak-ng's default speed (175) is
# too fast for its default beams, this one aligns.
WORDS_PER_MINUTE = 140


def espeak_ng() -> str:
    """Return espeak-ng's path, or skip the test saying how to install it."""
    path = shutil.which("espeak-ng")
    if path is None:
        pytest.skip(
            "espeak-ng is not installed (apt-get install espeak-ng): it speaks the test audio"
        )
    return path


def speak(text: str, path: Path, *, wpm: int = WORDS_PER_MINUTE) -> Path:
    """Write text spoken by espeak-ng as a WAV file at path."""
    subprocess.run(
        [espeak_ng(), "-v", "en-us", "-s", str(wpm), "-w", str(path), "--", text],
        check=True,
        capture_output=True,
    )
    return path


def spoken_monologue(
    texts: list[str], path: Path, *, pause: float = 0.6, wpm: int = WORDS_PER_MINUTE
) -> tuple[Path, list[float]]:
    """Write the texts spoken one after another with pauses; return the file and where each starts."""
    frames, starts, position = [], [], 0
    silence = bytes(2 * round(pause * RATE))
    for number, text in enumerate(texts):
        part = speak(text, path.with_name(f"{path.stem}-{number}.wav"), wpm=wpm)
        with wave.open(str(part), "rb") as source:
            data = source.readframes(source.getnframes())
        part.unlink()
        if number:
            frames.append(silence)
            position += len(silence) // 2
        starts.append(position / RATE)
        frames.append(data)
        position += len(data) // 2
    with wave.open(str(path), "wb") as sink:
        sink.setnchannels(1)
        sink.setsampwidth(2)
        sink.setframerate(RATE)
        sink.writeframes(b"".join(frames))
    return path, starts
