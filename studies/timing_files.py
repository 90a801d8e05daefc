"""A monologue's timing as Praat TextGrid (praatio) and ELAN .eaf (pympi-ling): written and read.

One file per monologue, two tiers: "words" (an interval per word) and "utterances" (one per
utterance), in seconds of the monologue's recording.
"""

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import pympi
from praatio import textgrid
from praatio.data_classes.interval_tier import IntervalTier

from studies.transcript import dictionary_spelling

WORDS_TIER = "words"
UTTERANCES_TIER = "utterances"
FORMATS = {"textgrid": ".TextGrid", "eaf": ".eaf"}
CONTENT_TYPES = {"textgrid": "text/plain; charset=utf-8", "eaf": "application/xml"}
MAX_TIMING_BYTES = 5 * 1024 * 1024
# An interval may end this far past the recording's end (rounding in other tools).
END_SLACK_SECONDS = 0.05


class TimingRefused(ValueError):
    """A timing file that cannot replace a monologue's alignment; the message says why."""


@dataclass(frozen=True)
class Interval:
    start: float
    end: float
    text: str


def textgrid_write(path: Path, *, words: Sequence[Interval], utterances: Sequence[Interval],
                   duration: float) -> None:  # fmt: skip
    """Write the two tiers as a long-format TextGrid at path."""
    grid = textgrid.Textgrid(minTimestamp=0.0, maxTimestamp=duration)
    for name, intervals in ((WORDS_TIER, words), (UTTERANCES_TIER, utterances)):
        entries = [(i.start, i.end, i.text) for i in intervals if i.end > i.start]
        grid.addTier(IntervalTier(name, entries, 0.0, duration))
    grid.save(str(path), format="long_textgrid", includeBlankSpaces=True)


def eaf_write(path: Path, *, words: Sequence[Interval], utterances: Sequence[Interval],
              media_name: str, media_type: str) -> None:  # fmt: skip
    """Write the two tiers as an ELAN file at path, linked to the recording by its name."""
    eaf = pympi.Eaf(author="Givenness")
    eaf.remove_tier("default")
    eaf.add_linked_file(media_name, relpath=media_name, mimetype=media_type)
    for name, intervals in ((UTTERANCES_TIER, utterances), (WORDS_TIER, words)):
        eaf.add_tier(name)
        for interval in intervals:
            start, end = round(interval.start * 1000), round(interval.end * 1000)
            if end > start:
                eaf.add_annotation(name, start, end, interval.text)
    eaf.to_file(str(path))


def _stored(data: bytes, suffix: str, folder: str) -> Path:
    path = Path(folder) / f"timing{suffix}"
    path.write_bytes(data)
    return path


def _textgrid_words(path: Path) -> list[Interval]:
    try:
        grid = textgrid.openTextgrid(str(path), includeEmptyIntervals=False, reportingMode="error")
    except Exception as error:  # praatio raises many kinds on a damaged file
        raise TimingRefused(f"the file is not a Praat TextGrid it can read ({error})") from None
    names = grid.tierNames
    if WORDS_TIER not in names:
        raise TimingRefused(
            f"the TextGrid has no tier named “{WORDS_TIER}” (its tiers: {', '.join(names) or 'none'})"
        )
    tier = grid.getTier(WORDS_TIER)
    if not isinstance(tier, IntervalTier):
        raise TimingRefused(f"the tier “{WORDS_TIER}” holds points, not intervals")
    return [Interval(float(e.start), float(e.end), e.label.strip()) for e in tier.entries
            if e.label.strip()]  # fmt: skip


def _eaf_words(path: Path) -> list[Interval]:
    content = path.read_bytes().upper()
    if b"<!DOCTYPE" in content or b"<!ENTITY" in content:
        raise TimingRefused(
            "the ELAN file declares a document type or entities, which it never does"
        )
    try:
        eaf = pympi.Eaf(str(path), suppress_version_warning=True)
    except Exception as error:  # ElementTree and pympi raise many kinds on a damaged file
        raise TimingRefused(f"the file is not an ELAN .eaf file it can read ({error})") from None
    names = list(eaf.get_tier_names())
    if WORDS_TIER not in names:
        raise TimingRefused(
            f"the ELAN file has no tier named “{WORDS_TIER}” (its tiers: {', '.join(names) or 'none'})"
        )
    try:
        annotations = eaf.get_annotation_data_for_tier(WORDS_TIER)
    except Exception as error:
        raise TimingRefused(f"the tier “{WORDS_TIER}” cannot be read ({error})") from None
    rows = []
    for annotation in sorted(annotations, key=lambda a: (a[0], a[1])):
        start, end, value = annotation[0], annotation[1], annotation[2]
        if start is None or end is None:
            raise TimingRefused(f"the annotation “{value}” of “{WORDS_TIER}” has no time")
        if str(value).strip():
            rows.append(Interval(start / 1000, end / 1000, str(value).strip()))
    return rows


def timing_read(
    *, data: bytes, name: str, words: Sequence[str], duration: float
) -> list[tuple[float, float]]:
    """Return each word's (start, end) from a TextGrid or .eaf upload, in the words' order.

    The words tier must hold the transcript's words in order, each once, inside the recording;
    raise TimingRefused naming the first that does not.
    """
    suffix = PurePosixPath(name).suffix.lower()
    if len(data) > MAX_TIMING_BYTES:
        raise TimingRefused(f"the file is larger than {MAX_TIMING_BYTES // 2**20} MB")
    if suffix not in (".textgrid", ".eaf"):
        raise TimingRefused("a timing file is a Praat .TextGrid or an ELAN .eaf")
    with tempfile.TemporaryDirectory(prefix="givenness-timing-") as folder:
        path = _stored(data, suffix, folder)
        intervals = _textgrid_words(path) if suffix == ".textgrid" else _eaf_words(path)
    if len(intervals) != len(words):
        raise TimingRefused(
            f"the tier “{WORDS_TIER}” has {len(intervals)} words; the transcript has {len(words)}"
        )
    times = []
    previous_end = 0.0
    for number, (interval, word) in enumerate(zip(intervals, words, strict=True), start=1):
        if dictionary_spelling(interval.text) != dictionary_spelling(word):
            raise TimingRefused(
                f"word {number} of the tier is “{interval.text}” where the transcript has “{word}”"
            )
        if not (math.isfinite(interval.start) and math.isfinite(interval.end)):
            raise TimingRefused(f"word {number} (“{word}”) has no finite time")
        if interval.start < 0 or interval.end > duration + END_SLACK_SECONDS:
            raise TimingRefused(
                f"word {number} (“{word}”, {interval.start:.3f}\u2013{interval.end:.3f} s) lies outside "
                f"the recording (0\u2013{duration:.3f} s)"
            )
        if interval.end < interval.start or interval.start < previous_end - 1e-6:
            raise TimingRefused(f"word {number} (“{word}”) starts before the word before it ends")
        previous_end = interval.end
        times.append((round(interval.start, 3), round(min(interval.end, duration), 3)))
    return times
