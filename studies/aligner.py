"""Forced alignment of speech to its transcript with pocketsphinx: when each word is spoken.

Pure computation on samples and words (no Django): the services in studies.alignment decode a
recording, call align() and store what it found.
"""

import math
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from difflib import SequenceMatcher

import numpy as np
from pocketsphinx import Decoder

from studies.pronunciations import pronunciations_of
from studies.transcript import dictionary_spelling

RATE = 16000
FRAME_SECONDS = 0.01  # the decoder's frame rate: 100 per second
# The retry ladder: the default beam, then wider ones (smaller values), each also for phone
# transitions, word exits and last phones. A wider beam finds alignments of faster or less
# clear speech, at more time and memory; past the last the audio does not match the text.
BEAMS = (1e-48, 1e-64, 1e-80)
# A run of words the whole alignment missed is aligned again with CONTEXT_WORDS timed words on
# either side, in their audio and this much more.
GAP_MARGIN_SECONDS = 0.15
CONTEXT_WORDS = 2
# Silence after the end: without it the decoder often passes over the last words when they run
# to the end of the audio.
_TAIL = np.zeros(round(0.3 * RATE), dtype=np.float32)
_FILLERS = ("<s>", "</s>", "<sil>", "[")
_BEAM_OPTIONS = ("beam", "pbeam", "wbeam", "lpbeam", "lponlybeam")

Progress = Callable[[int, int, str], None]


class AlignmentError(Exception):
    """The audio could not be aligned to the words at any beam; the message says why."""


@dataclass(frozen=True)
class TimedWord:
    """Where the audio speaks one word: start and end in seconds, acoustic score per frame."""

    start: float
    end: float
    score: float


@dataclass
class Alignment:
    """The words' times in order (None where a word was not found) and how they were found."""

    words: list[TimedWord | None]
    beam: float
    score: float
    realigned: list[int] = field(default_factory=list)

    @property
    def found(self) -> int:
        return sum(word is not None for word in self.words)


def _log(probability: float) -> float:
    # A long word's probability underflows to 0 as a float: the floor keeps it finite.
    return math.log(probability) if probability > 0 else -745.0


def _decoder(beam: float, dictionary_path: str) -> Decoder:
    """Return a decoder for beam that knows only the words to align (no language model).

    With a dictionary of only these words and no language model a decoder loads in tens of
    milliseconds and ~40 MB, so each alignment makes its own: a study's lexicon never reaches
    another's alignment, and no state is shared between threads.
    """
    # The first rung is pocketsphinx's own configuration; the wider ones widen every beam.
    beams = {} if beam == BEAMS[0] else dict.fromkeys(_BEAM_OPTIONS, beam)
    return Decoder(
        samprate=RATE, loglevel="FATAL", lm=None, dict=dictionary_path, dither=True, seed=1, **beams
    )


def pronunciations_needed(
    words: Sequence[str], lexicon: Mapping[str, str]
) -> tuple[dict[str, tuple[str, ...]], list[str]]:
    """Return the pronunciations of every distinct word, and the words that have none."""
    known, unknown = {}, []
    for word in dict.fromkeys(dictionary_spelling(w) for w in words):
        variants = pronunciations_of(word, lexicon)
        if variants:
            known[word] = variants
        else:
            unknown.append(word)
    return known, unknown


def _dictionary_lines(pronunciations: Mapping[str, tuple[str, ...]]) -> list[str]:
    # The decoder's own convention: a word's second pronunciation is "word(2)".
    return [
        f"{word}{f'({n})' if n > 1 else ''} {phones}\n"
        for word, variants in pronunciations.items()
        for n, phones in enumerate(variants, start=1)
    ]


def _pcm(samples: np.ndarray) -> bytes:
    return (np.clip(samples, -1.0, 1.0) * 32767).astype("<i2").tobytes()


def _decode(
    decoder: Decoder, samples: np.ndarray, words: Sequence[str]
) -> list[tuple[str, int, int, float]] | None:
    """Return the decoder's word segments (word, first frame, last frame, log score) or None."""
    try:
        decoder.set_align_text(" ".join(words))
    except RuntimeError as error:
        raise AlignmentError(f"the words cannot be aligned ({error})") from None
    decoder.start_utt()
    # The whole recording in one call: its cepstral mean is then the recording's own, which
    # aligns where a running estimate from the default starting values does not.
    decoder.process_raw(_pcm(np.concatenate([samples, _TAIL])), False, True)
    decoder.end_utt()
    if decoder.hyp() is None:
        return None
    return [
        (s.word.split("(")[0], s.start_frame, s.end_frame, _log(s.ascore))
        for s in decoder.seg()
        if not s.word.startswith(_FILLERS)
    ]


def _matched(
    segments: list[tuple[str, int, int, float]], words: Sequence[str], offset: float = 0.0
) -> list[TimedWord | None]:
    """Return each word's time from the segments, None for words the decoder passed over."""
    timed: list[TimedWord | None] = [None] * len(words)
    matcher = SequenceMatcher(a=list(words), b=[s[0] for s in segments], autojunk=False)
    for block in matcher.get_matching_blocks():
        for k in range(block.size):
            _, first, last, score = segments[block.b + k]
            frames = last - first + 1
            timed[block.a + k] = TimedWord(
                start=round(offset + first * FRAME_SECONDS, 3),
                end=round(offset + (last + 1) * FRAME_SECONDS, 3),
                score=score / frames,
            )
    return timed


def _runs(missing: list[int]) -> list[tuple[int, int]]:
    runs: list[tuple[int, int]] = []
    for index in missing:
        if runs and runs[-1][1] == index - 1:
            runs[-1] = (runs[-1][0], index)
        else:
            runs.append((index, index))
    return runs


def align(
    samples: np.ndarray,
    words: Sequence[str],
    *,
    lexicon: Mapping[str, str] | None = None,
    beams: Sequence[float] = BEAMS,
    progress: Progress | None = None,
) -> Alignment:
    """Return when each of words is spoken in samples (16 kHz mono float), trying wider beams.

    A beam that times every word ends the ladder; otherwise the one that timed most is kept and
    each run of missed words is aligned again between its neighbours. Raise AlignmentError when
    a word has no pronunciation or no beam aligns anything.
    """
    spellings = [dictionary_spelling(w) for w in words]
    if not spellings:
        raise AlignmentError("there are no words to align")
    pronunciations, unknown = pronunciations_needed(spellings, lexicon or {})
    if unknown:
        raise AlignmentError(f"no pronunciation for {', '.join(unknown)}")
    best: Alignment | None = None
    with tempfile.TemporaryDirectory(prefix="givenness-align-") as folder:
        dictionary_path = os.path.join(folder, "words.dict")
        with open(dictionary_path, "w", encoding="utf-8") as sink:
            sink.writelines(_dictionary_lines(pronunciations))
        for rung, beam in enumerate(beams):
            decoder = _decoder(beam, dictionary_path)

            if progress is not None:
                progress(rung, len(beams), f"aligning (beam {beam:g})")
            segments = _decode(decoder, samples, spellings)
            if segments is None:
                continue
            timed = _matched(segments, spellings)
            found = [t for t in timed if t is not None]
            score = float(np.mean([t.score for t in found])) if found else -math.inf
            candidate = Alignment(words=timed, beam=beam, score=score)
            if best is None or candidate.found > best.found:
                best = candidate
            if best.found == len(spellings):
                break
        if best is None:
            raise AlignmentError(
                "the recording does not match the transcript: no alignment was found, even with "
                f"the widest beam ({beams[-1]:g})"
            )
        if progress is not None:
            progress(len(beams), len(beams), "aligned")
        if best.found < len(spellings):
            _gaps_realign(best, samples, spellings, dictionary_path, beams)
    return best


def _gaps_realign(
    result: Alignment,
    samples: np.ndarray,
    words: Sequence[str],
    dictionary_path: str,
    beams: Sequence[float],
) -> None:
    """Align each run of missed words again, with the timed words around it, in their audio.

    The decoder sometimes passes over the last words of a long recording although they are
    there; aligned with a few neighbours in the audio between them, they are found. Each rung of
    the ladder is tried until one times every word of the window.
    """
    seconds = len(samples) / RATE
    missing = [i for i, t in enumerate(result.words) if t is None]
    decoders: dict[float, Decoder] = {}
    for first, last in _runs(missing):
        low_index = first
        while low_index > 0 and first - low_index < CONTEXT_WORDS and result.words[low_index - 1]:
            low_index -= 1
        high_index = last
        while (
            high_index + 1 < len(words)
            and high_index - last < CONTEXT_WORDS
            and result.words[high_index + 1]
        ):
            high_index += 1
        begin = result.words[low_index].start if low_index < first else 0.0
        if low_index == first and first > 0 and result.words[first - 1]:
            begin = result.words[first - 1].end
        end = result.words[high_index].end if high_index > last else seconds
        begin, end = max(0.0, begin - GAP_MARGIN_SECONDS), min(seconds, end + GAP_MARGIN_SECONDS)
        window = samples[round(begin * RATE) : round(end * RATE)]
        if len(window) < RATE * 0.05:
            continue
        span = words[low_index : high_index + 1]
        for beam in beams:
            if beam not in decoders:
                decoders[beam] = _decoder(beam, dictionary_path)
            segments = _decode(decoders[beam], window, span)
            timed = _matched(segments, span, offset=begin) if segments is not None else [None]
            if all(t is not None for t in timed):
                break
        else:
            continue
        # The run's words only: its neighbours keep the times the whole alignment gave them.
        low = result.words[first - 1].end if first > 0 and result.words[first - 1] else 0.0
        high = (
            result.words[last + 1].start
            if last + 1 < len(words) and result.words[last + 1]
            else seconds
        )
        for index in range(first, last + 1):
            word = timed[index - low_index]
            start, stop = max(low, word.start), min(high, word.end)
            if stop <= start:
                break
            result.words[index] = TimedWord(start=start, end=stop, score=word.score)
            result.realigned.append(index)
            low = stop


# How an alignment that found words can still fit badly; each threshold sits well clear of what
# correct alignments of the demo's monologues reach (worst three-word mean -8.6 per frame, mean
# -4.3, longest word 0.65 s, no unaligned speech), so a correct pair is never flagged.
LOW_SCORE_WINDOW = 3
LOW_SCORE_PER_FRAME = -10.0
LOW_MEAN_PER_FRAME = -6.0
LONGEST_WORD_SECONDS = 1.5
SECONDS_PER_PHONE = 0.35
UNSPOKEN_SPEECH_SECONDS = 0.5
_SPEECH_LEVEL = 0.1  # of the loud frames' level (95th percentile)


@dataclass(frozen=True)
class FitProblem:
    """Words first..last (1-based, in the whole monologue) that do not fit the recording.

    what follows "Words 3 to 5 of monologue 2": a phrase, or a colon and a clause.
    """

    first: int
    last: int
    what: str

    def as_dict(self) -> dict:
        return {"first": self.first, "last": self.last, "what": self.what}


def _speech_frames(samples: np.ndarray) -> np.ndarray:
    """Return per 10 ms frame whether it is louder than silence (a fraction of the loud level)."""
    size = round(FRAME_SECONDS * RATE)
    frames = len(samples) // size
    if frames == 0:
        return np.zeros(0, dtype=bool)
    rms = np.sqrt(np.mean(samples[: frames * size].reshape(frames, size) ** 2, axis=1))
    loud = float(np.percentile(rms, 95))
    return rms > max(loud * _SPEECH_LEVEL, 1e-4)


def _speech_total(flags: np.ndarray) -> int:
    """Return how many frames are speech, counting only runs of 50 ms or more (not clicks)."""
    total = run = 0
    for flag in [*flags, False]:
        if flag:
            run += 1
            continue
        total += run if run >= 5 else 0
        run = 0
    return total


def fit_problems(
    alignment: Alignment, samples: np.ndarray, phones: Sequence[int]
) -> list[FitProblem]:
    """Return where an alignment fits badly: words not found, scored low, implausibly long, or
    speech between words that the transcript does not have. phones: each word's phone count."""
    words = alignment.words
    problems = [
        FitProblem(first + 1, last + 1, "could not be found in the recording")
        for first, last in _runs([i for i, w in enumerate(words) if w is None])
    ]
    scores = [w.score if w is not None else None for w in words]
    low = set()
    for begin in range(max(0, len(words) - LOW_SCORE_WINDOW + 1)):
        window = scores[begin : begin + LOW_SCORE_WINDOW]
        if None not in window and np.mean(window) < LOW_SCORE_PER_FRAME:
            low.update(range(begin, begin + LOW_SCORE_WINDOW))
    problems += [
        FitProblem(
            first + 1, last + 1, ": low acoustic score, the recording may say something else there"
        )
        for first, last in _runs(sorted(low))
    ]
    long = [
        i
        for i, w in enumerate(words)
        if w is not None
        and w.end - w.start > max(LONGEST_WORD_SECONDS, SECONDS_PER_PHONE * phones[i])
    ]
    problems += [
        FitProblem(first + 1, last + 1, ": implausibly long in the recording")
        for first, last in _runs(long)
    ]
    speech = _speech_frames(samples)
    timed = [(i, w) for i, w in enumerate(words) if w is not None]
    limit = round(UNSPOKEN_SPEECH_SECONDS / FRAME_SECONDS)
    edges = [(-1, 0.0)] + [(i, w.end) for i, w in timed]
    starts = [w.start for _, w in timed] + [len(samples) / RATE]
    for (index, gap_start), gap_end in zip(edges, starts, strict=True):
        frames = speech[round(gap_start / FRAME_SECONDS) : round(gap_end / FRAME_SECONDS)]
        if _speech_total(frames) >= limit:
            after = index + 1  # 0-based index of the next word, len(words) at the end
            first, last = max(1, after), min(len(words), after + 1)
            where = (
                ": the recording has speech before them that the transcript lacks"
                if index < 0
                else ": the recording has speech after them that the transcript lacks"
                if after >= len(words)
                else ": the recording has speech between them that the transcript lacks"
            )
            problems.append(FitProblem(first, last, where))
    if timed and alignment.score < LOW_MEAN_PER_FRAME:
        problems.append(
            FitProblem(
                1,
                len(words),
                ": the whole transcript fits the recording poorly (low acoustic score)",
            )
        )
    return sorted(problems, key=lambda p: (p.first, p.last))
