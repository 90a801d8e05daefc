"""A monologue's timing as Praat TextGrid (praatio) and ELAN .eaf (pympi-ling): written and read.

One file per monologue, two tiers: "words" (an interval per word) and "utterances" (one per
utterance), in seconds of the monologue's recording. Every interval tier of such a file is read
too (tiers_read), for importing cue tiers.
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


def _textgrid_open(path: Path) -> textgrid.Textgrid:
    try:
        return textgrid.openTextgrid(str(path), includeEmptyIntervals=False, reportingMode="error")
    except Exception as error:  # praatio raises many kinds on a damaged file
        raise TimingRefused(f"the file is not a Praat TextGrid it can read ({error})") from None


def _textgrid_intervals(grid: textgrid.Textgrid, name: str) -> list[Interval]:
    tier = grid.getTier(name)
    if not isinstance(tier, IntervalTier):
        raise TimingRefused(f"the tier “{name}” holds points, not intervals")
    return [Interval(float(e.start), float(e.end), e.label.strip()) for e in tier.entries
            if e.label.strip()]  # fmt: skip


def _textgrid_words(path: Path) -> list[Interval]:
    grid = _textgrid_open(path)
    names = grid.tierNames
    if WORDS_TIER not in names:
        raise TimingRefused(
            f"the TextGrid has no tier named “{WORDS_TIER}” (its tiers: {', '.join(names) or 'none'})"
        )
    return _textgrid_intervals(grid, WORDS_TIER)


def _eaf_open(path: Path) -> pympi.Eaf:
    content = path.read_bytes()
    if b"<!DOCTYPE" in content.upper() or b"<!ENTITY" in content.upper():
        raise TimingRefused(
            "the ELAN file declares a document type or entities, which it never does"
        )
    # ELAN writes UTF-8; another encoding (UTF-16) would hide a declaration from the check above.
    if b"\x00" in content:
        raise TimingRefused("the ELAN file is not UTF-8 text, which ELAN always writes")
    try:
        return pympi.Eaf(str(path), suppress_version_warning=True)
    except Exception as error:  # ElementTree and pympi raise many kinds on a damaged file
        raise TimingRefused(f"the file is not an ELAN .eaf file it can read ({error})") from None


def _eaf_intervals(eaf: pympi.Eaf, name: str) -> list[Interval]:
    try:
        annotations = eaf.get_annotation_data_for_tier(name)
    except Exception as error:
        raise TimingRefused(f"the tier “{name}” cannot be read ({error})") from None
    rows = []
    for annotation in sorted(annotations, key=lambda a: (a[0] is None, a[0] or 0, a[1] or 0)):
        start, end, value = annotation[0], annotation[1], annotation[2]
        if start is None or end is None:
            raise TimingRefused(f"the annotation “{value}” of “{name}” has no time")
        if str(value).strip():
            rows.append(Interval(start / 1000, end / 1000, str(value).strip()))
    return rows


def _eaf_words(path: Path) -> list[Interval]:
    eaf = _eaf_open(path)
    names = list(eaf.get_tier_names())
    if WORDS_TIER not in names:
        raise TimingRefused(
            f"the ELAN file has no tier named “{WORDS_TIER}” (its tiers: {', '.join(names) or 'none'})"
        )
    return _eaf_intervals(eaf, WORDS_TIER)


def _checked_suffix(data: bytes, name: str) -> str:
    suffix = PurePosixPath(name).suffix.lower()
    if len(data) > MAX_TIMING_BYTES:
        raise TimingRefused(f"the file is larger than {MAX_TIMING_BYTES // 2**20} MB")
    if suffix not in (".textgrid", ".eaf"):
        raise TimingRefused("a timing file is a Praat .TextGrid or an ELAN .eaf")
    return suffix


def timing_read(
    *, data: bytes, name: str, words: Sequence[str], duration: float
) -> list[tuple[float, float]]:
    """Return each word's (start, end) from a TextGrid or .eaf upload, in the words' order.

    The words tier must hold the transcript's words in order, each once, inside the recording;
    raise TimingRefused naming the first that does not.
    """
    suffix = _checked_suffix(data, name)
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


# Bounds on what a file of annotation tiers may hold, so that its mapping stays a page.
MAX_TIERS = 50
MAX_TIER_NAME_CHARS = 100
MAX_VALUE_CHARS = 200


@dataclass(frozen=True)
class Tier:
    """One interval tier of an annotation file: its name and its non-empty intervals in order."""

    name: str
    intervals: tuple[Interval, ...]

    @property
    def values(self) -> list[str]:
        """Return the tier's distinct values in the order they first occur."""
        return list(dict.fromkeys(interval.text for interval in self.intervals))


def _checked_tier(name: str, intervals: Sequence[Interval]) -> Tier:
    if len(name) > MAX_TIER_NAME_CHARS:
        raise TimingRefused(f"a tier's name is longer than {MAX_TIER_NAME_CHARS} characters")
    for interval in intervals:
        where = f"“{interval.text[:40]}” of the tier “{name}”"
        if not (math.isfinite(interval.start) and math.isfinite(interval.end)):
            raise TimingRefused(f"the annotation {where} has no finite time")
        if interval.start < 0:
            raise TimingRefused(f"the annotation {where} starts before 0 s")
        if interval.end <= interval.start:
            raise TimingRefused(
                f"the annotation {where} ends before it starts "
                f"({interval.start:.3f}\u2013{interval.end:.3f} s)"
            )
        if len(interval.text) > MAX_VALUE_CHARS:
            raise TimingRefused(
                f"an annotation of the tier “{name}” is longer than {MAX_VALUE_CHARS} characters"
            )
    return Tier(name, tuple(sorted(intervals, key=lambda i: (i.start, i.end, i.text))))


def tiers_read(*, data: bytes, name: str) -> list[Tier]:
    """Return every interval tier of a TextGrid or .eaf upload, in the file's order.

    Point tiers are left out (an annotation needs a duration); raise TimingRefused for a file
    that cannot be read, too many tiers, or an annotation whose time is not finite, negative
    or empty.
    """
    suffix = _checked_suffix(data, name)
    with tempfile.TemporaryDirectory(prefix="givenness-tiers-") as folder:
        path = _stored(data, suffix, folder)
        if suffix == ".textgrid":
            grid = _textgrid_open(path)
            names = [n for n in grid.tierNames if isinstance(grid.getTier(n), IntervalTier)]
            if len(names) > MAX_TIERS:
                raise TimingRefused(f"the file has more than {MAX_TIERS} tiers")
            tiers = [_checked_tier(n, _textgrid_intervals(grid, n)) for n in names]
        else:
            eaf = _eaf_open(path)
            names = list(eaf.get_tier_names())
            if len(names) > MAX_TIERS:
                raise TimingRefused(f"the file has more than {MAX_TIERS} tiers")
            tiers = [_checked_tier(n, _eaf_intervals(eaf, n)) for n in names]
    if not any(tier.intervals for tier in tiers):
        raise TimingRefused("the file has no tier with an annotated interval")
    return tiers
