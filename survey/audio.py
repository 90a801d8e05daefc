"""The recordings of the sound check's spoken words."""

from pathlib import Path

AUDIO_CHECK_WORDS = ("apple", "river", "candle", "window")
# Kept out of the static files, so that no public URL names the word a recording says.
AUDIO_CHECK_FOLDER = Path(__file__).resolve().parent / "audio_check"
# In the order a browser tries them: Ogg, then MP3 for the browsers that play no Ogg (Safari, iOS).
AUDIO_CHECK_SUFFIXES = (".ogg", ".mp3")


def audio_check_files(word: str) -> list[Path]:
    """Return the recordings of a sound-check word that exist, in the order browsers try them."""
    paths = [AUDIO_CHECK_FOLDER / f"{word}{suffix}" for suffix in AUDIO_CHECK_SUFFIXES]
    return [path for path in paths if path.is_file()]


def audio_check_missing() -> list[str]:
    """Return the file names of the sound check's recordings that are missing, word by word."""
    return [
        f"{word}{suffix}"
        for word in AUDIO_CHECK_WORDS
        for suffix in AUDIO_CHECK_SUFFIXES
        if not (AUDIO_CHECK_FOLDER / f"{word}{suffix}").is_file()
    ]
