"""The headphone screens' sounds, made with numpy from the published parameters (no Django).

Antiphase test (Woods et al. 2017): each trial plays three 200 Hz tones; one is 6 dB quieter,
one is in antiphase between the ears. Over headphones the quiet tone is the quietest; over
loudspeakers the antiphase tone cancels in the air and seems quieter, so the answer is missed.

Huggins-pitch test (Milne et al. 2021): each trial plays three bursts of white noise; in one of
them one ear's noise is shifted by 180 degrees in a band of +-6 % around 600 Hz. Over
headphones that burst holds a faint pitch (the "beep"); over loudspeakers all three sound alike.

The calibration sound is diotic white noise at the level of the screens' loudest sounds, so
that a level set on it is the level of the screens and of the study after them.
"""

import io
import wave

import numpy as np

RATE = 44_100
# The published parameters.
ANTIPHASE_FREQUENCY = 200.0  # Hz
ANTIPHASE_TONE_SECONDS = 1.0
ANTIPHASE_RAMP_SECONDS = 0.1
ANTIPHASE_QUIET_DB = -6.0
HUGGINS_CENTRE = 600.0  # Hz
HUGGINS_BANDWIDTH = 0.06  # +-6 % of the centre frequency
HUGGINS_BURST_SECONDS = 1.0
HUGGINS_RAMP_SECONDS = 0.02
GAP_SECONDS = 0.5
INTERVALS = 3
# The loudest sounds' RMS, well below full scale: the participant sets the level on it.
LEVEL_DBFS = -23.0
CALIBRATION_SECONDS = 8.0


def db_to_gain(db: float) -> float:
    """Return the amplitude factor of a level change in decibels."""
    return float(10.0 ** (db / 20.0))


def rms(signal: np.ndarray) -> float:
    """Return the root mean square of a signal."""
    return float(np.sqrt(np.mean(np.square(signal, dtype=np.float64))))


def ramp(signal: np.ndarray, seconds: float, rate: int = RATE) -> np.ndarray:
    """Return signal (samples x channels) with raised-cosine onset and offset ramps."""
    n = round(seconds * rate)
    envelope = np.ones(len(signal))
    if n:
        rise = 0.5 - 0.5 * np.cos(np.pi * np.arange(n) / n)
        envelope[:n] = rise
        envelope[-n:] = rise[::-1]
    return signal * envelope[:, None]


def _scaled(signal: np.ndarray, db: float = 0.0) -> np.ndarray:
    """Return signal scaled so that its RMS is LEVEL_DBFS + db."""
    return signal * (db_to_gain(LEVEL_DBFS + db) / rms(signal))


def _tone(*, antiphase: bool, db: float, rate: int) -> np.ndarray:
    """Return one 200 Hz tone of the antiphase test, in phase or in antiphase between the ears."""
    t = np.arange(round(ANTIPHASE_TONE_SECONDS * rate)) / rate
    mono = _scaled(np.sin(2 * np.pi * ANTIPHASE_FREQUENCY * t), db)
    stereo = np.column_stack([mono, -mono if antiphase else mono])
    return ramp(stereo, ANTIPHASE_RAMP_SECONDS, rate)


def huggins_band(rate: int, n: int) -> np.ndarray:
    """Return the mask of the rfft bins whose phase one ear's noise has shifted."""
    frequencies = np.fft.rfftfreq(n, 1 / rate)
    low = HUGGINS_CENTRE * (1 - HUGGINS_BANDWIDTH)
    high = HUGGINS_CENTRE * (1 + HUGGINS_BANDWIDTH)
    return (frequencies >= low) & (frequencies <= high)


def huggins_noise(rng: np.random.Generator, *, shifted: bool, rate: int = RATE) -> np.ndarray:
    """Return one noise burst (samples x 2) before ramps: diotic, or with the band shifted."""
    n = round(HUGGINS_BURST_SECONDS * rate)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    left = np.fft.irfft(spectrum, n)
    # A 180 degree shift is a sign change of the band's bins: the magnitudes stay the same.
    right = (
        np.fft.irfft(np.where(huggins_band(rate, n), -spectrum, spectrum), n) if shifted else left
    )
    gain = db_to_gain(LEVEL_DBFS) / rms(left)
    return np.column_stack([left * gain, right * gain])


def _sequence(intervals: list[np.ndarray], rate: int) -> np.ndarray:
    """Return the intervals one after the other with the published gap between them."""
    gap = np.zeros((round(GAP_SECONDS * rate), 2))
    parts: list[np.ndarray] = []
    for i, interval in enumerate(intervals):
        if i:
            parts.append(gap)
        parts.append(interval)
    return np.concatenate(parts)


def _check_answer(answer: int) -> None:
    if not 1 <= answer <= INTERVALS:
        raise ValueError(f"answer must be 1, 2 or 3, not {answer!r}")


def antiphase_trial(answer: int, rng: np.random.Generator, *, rate: int = RATE) -> np.ndarray:
    """Return one antiphase trial (samples x 2) whose quiet tone is interval answer (1-3)."""
    _check_answer(answer)
    others = [{"antiphase": True, "db": 0.0}, {"antiphase": False, "db": 0.0}]
    rng.shuffle(others)
    tones = []
    for position in range(1, INTERVALS + 1):
        kind = (
            {"antiphase": False, "db": ANTIPHASE_QUIET_DB} if position == answer else others.pop()
        )
        tones.append(_tone(rate=rate, **kind))
    return _sequence(tones, rate)


def huggins_trial(answer: int, rng: np.random.Generator, *, rate: int = RATE) -> np.ndarray:
    """Return one Huggins-pitch trial (samples x 2) whose beep is in interval answer (1-3)."""
    _check_answer(answer)
    bursts = [
        ramp(huggins_noise(rng, shifted=position == answer, rate=rate), HUGGINS_RAMP_SECONDS, rate)
        for position in range(1, INTERVALS + 1)
    ]
    return _sequence(bursts, rate)


def calibration_sound(rng: np.random.Generator, *, rate: int = RATE) -> np.ndarray:
    """Return the steady calibration noise (samples x 2), diotic, at the screens' level."""
    mono = _scaled(rng.standard_normal(round(CALIBRATION_SECONDS * rate)))
    return ramp(np.column_stack([mono, mono]), HUGGINS_RAMP_SECONDS, rate)


def balanced_answers(n: int, rng: np.random.Generator) -> list[int]:
    """Return n answers (1-3): each block of three trials holds every interval once.

    The blocks are drawn one after another, so the first n answers of a longer draw with the
    same seed are the same: adding trials to a screen keeps the trials it had.
    """
    blocks = -(-n // INTERVALS)
    answers = [int(a) for _ in range(blocks) for a in rng.permutation(np.arange(1, INTERVALS + 1))]
    return answers[:n]


def wav_bytes(signal: np.ndarray, rate: int = RATE) -> bytes:
    """Return signal (samples x 2, within -1..1) as a 16-bit PCM stereo WAV file."""
    if signal.ndim != 2 or signal.shape[1] != 2:
        raise ValueError("a stereo signal is samples x 2")
    if np.max(np.abs(signal)) > 1.0:
        raise ValueError("the signal clips: its samples must stay within -1..1")
    pcm = np.round(signal * 32767).astype("<i2")
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as out:
        out.setnchannels(2)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(pcm.tobytes())
    return buffer.getvalue()


def wav_signal(data: bytes) -> tuple[np.ndarray, int]:
    """Return the samples (samples x channels, -1..1) and rate of a 16-bit PCM WAV file."""
    with wave.open(io.BytesIO(data), "rb") as source:
        if source.getsampwidth() != 2:
            raise ValueError("not 16-bit PCM")
        channels, rate = source.getnchannels(), source.getframerate()
        frames = source.readframes(source.getnframes())
    pcm = np.frombuffer(frames, dtype="<i2").reshape(-1, channels)
    return pcm.astype(np.float64) / 32767, rate


def interval_starts() -> list[float]:
    """Return when each of a trial's three intervals starts, in seconds (both screens alike)."""
    return [i * (ANTIPHASE_TONE_SECONDS + GAP_SECONDS) for i in range(INTERVALS)]


def trial_seconds() -> float:
    """Return the duration of one trial of either screen (both have three 1 s intervals)."""
    return INTERVALS * ANTIPHASE_TONE_SECONDS + (INTERVALS - 1) * GAP_SECONDS
