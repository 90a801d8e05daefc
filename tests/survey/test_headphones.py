"""The headphone screens' sounds: the published phases, levels and bands, in a valid WAV file."""

import numpy as np
import pytest

from survey import headphones as hp

RATE = hp.RATE
TONE = round(hp.ANTIPHASE_TONE_SECONDS * RATE)
STEP = round((hp.ANTIPHASE_TONE_SECONDS + hp.GAP_SECONDS) * RATE)


def intervals(signal: np.ndarray) -> list[np.ndarray]:
    """Return a trial's three intervals (samples x 2), cut where the generator placed them."""
    return [signal[i * STEP : i * STEP + TONE] for i in range(hp.INTERVALS)]


def level_db(signal: np.ndarray) -> float:
    return 20 * np.log10(hp.rms(signal))


def kind(interval: np.ndarray) -> str:
    left, right = interval[:, 0], interval[:, 1]
    if np.allclose(left, -right):
        return "antiphase"
    assert np.array_equal(left, right)
    return "in phase"


@pytest.mark.parametrize("answer", [1, 2, 3])
def test_the_antiphase_trial_has_one_tone_in_antiphase_and_the_quiet_tone_at_the_answer(answer):
    signal = hp.antiphase_trial(answer, np.random.default_rng(answer))
    assert signal.shape == (round(hp.trial_seconds() * RATE), 2)
    parts = intervals(signal)
    kinds = [kind(part) for part in parts]
    assert kinds.count("antiphase") == 1
    assert kinds[answer - 1] == "in phase"
    levels = [level_db(part) for part in parts]
    loud = [level for i, level in enumerate(levels) if i != answer - 1]
    # The two loud tones (in phase and antiphase) at the same level, the quiet one 6 dB below.
    assert loud[0] == pytest.approx(loud[1], abs=0.01)
    assert levels[answer - 1] - loud[0] == pytest.approx(hp.ANTIPHASE_QUIET_DB, abs=0.01)
    # The tones are 200 Hz, and the gaps between them are silent.
    spectrum = np.abs(np.fft.rfft(parts[0][:, 0]))
    assert np.fft.rfftfreq(TONE, 1 / RATE)[np.argmax(spectrum)] == pytest.approx(200, abs=1)
    assert not signal[TONE:STEP].any() and not signal[STEP + TONE : 2 * STEP].any()


def test_the_antiphase_tones_sum_to_silence_in_the_air_but_not_the_others():
    signal = hp.antiphase_trial(1, np.random.default_rng(0))
    mono = [part[:, 0] + part[:, 1] for part in intervals(signal)]
    silent = [hp.rms(m) < 1e-9 for m in mono]
    assert silent.count(True) == 1 and not silent[0]


def test_the_tones_ramp_up_and_down_for_100_ms():
    tone = intervals(hp.antiphase_trial(2, np.random.default_rng(1)))[0][:, 0]
    ramp = round(hp.ANTIPHASE_RAMP_SECONDS * RATE)
    assert abs(tone[0]) < 1e-9 and abs(tone[-1]) < 1e-3
    peak = np.max(np.abs(tone))
    assert np.max(np.abs(tone[: ramp // 4])) < 0.2 * peak
    assert np.max(np.abs(tone[ramp : ramp + RATE // 100])) == pytest.approx(peak, rel=0.01)


def cross_phase(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the frequencies and the interaural phase difference (radians, 0..pi) per bin."""
    frequencies = np.fft.rfftfreq(len(left), 1 / RATE)
    phase = np.abs(np.angle(np.fft.rfft(left) * np.conj(np.fft.rfft(right))))
    return frequencies, phase


def test_the_huggins_burst_shifts_the_phase_by_180_degrees_in_the_published_band_only():
    left, right = hp.huggins_noise(np.random.default_rng(3), shifted=True).T
    frequencies, phase = cross_phase(left, right)
    band = (frequencies >= 600 * 0.94) & (frequencies <= 600 * 1.06)
    assert band.sum() > 50
    assert np.allclose(phase[band], np.pi)
    assert np.allclose(phase[~band], 0, atol=1e-6)
    # Just outside the band the ears agree again.
    outside = (frequencies > 600 * 1.08) | (frequencies < 600 * 0.92)
    assert np.allclose(phase[outside], 0, atol=1e-6)


def test_the_huggins_channels_have_equal_magnitude_spectra():
    left, right = hp.huggins_noise(np.random.default_rng(4), shifted=True).T
    assert np.allclose(np.abs(np.fft.rfft(left)), np.abs(np.fft.rfft(right)), rtol=1e-9, atol=1e-9)
    assert hp.rms(left) == pytest.approx(hp.rms(right), rel=1e-9)


@pytest.mark.parametrize("answer", [1, 2, 3])
def test_the_huggins_trial_holds_the_beep_in_the_answer_interval_only(answer):
    signal = hp.huggins_trial(answer, np.random.default_rng(10 + answer))
    parts = intervals(signal)
    for position, part in enumerate(parts, start=1):
        left, right = part.T
        if position == answer:
            assert not np.array_equal(left, right)
            # After the equal ramps the magnitude spectra still agree in every band.
            ml, mr = np.abs(np.fft.rfft(left)), np.abs(np.fft.rfft(right))
            assert np.sum(ml**2) == pytest.approx(np.sum(mr**2), rel=0.02)
            frequencies, phase = cross_phase(left, right)
            core = (frequencies >= 600 * 0.97) & (frequencies <= 600 * 1.03)
            assert np.median(phase[core]) > 0.9 * np.pi
        else:
            assert np.array_equal(left, right)  # diotic: the same noise in both ears
        assert level_db(part) == pytest.approx(hp.LEVEL_DBFS, abs=0.5)
    # Each burst is fresh noise.
    assert not np.allclose(parts[0][:, 0], parts[1][:, 0])


def test_the_calibration_noise_is_steady_diotic_and_at_the_screens_level():
    signal = hp.calibration_sound(np.random.default_rng(5))
    assert np.array_equal(signal[:, 0], signal[:, 1])
    assert len(signal) == round(hp.CALIBRATION_SECONDS * RATE)
    # The loudest tones' steady part (between their ramps) is at the calibration's level.
    ramp = round(hp.ANTIPHASE_RAMP_SECONDS * RATE)
    loudest = level_db(intervals(hp.antiphase_trial(1, np.random.default_rng(5)))[1][ramp:-ramp])
    assert loudest == pytest.approx(hp.LEVEL_DBFS, abs=0.01)
    assert level_db(signal) == pytest.approx(loudest, abs=0.1)
    # Steady: every second of it within half a decibel of the others.
    seconds = [level_db(signal[i * RATE : (i + 1) * RATE]) for i in range(1, 7)]
    assert max(seconds) - min(seconds) < 0.5


def test_balanced_answers_spread_each_block_of_three_over_the_intervals():
    answers = hp.balanced_answers(6, np.random.default_rng(7))
    assert sorted(answers) == [1, 1, 2, 2, 3, 3]
    assert sorted(answers[:3]) == [1, 2, 3]
    # More trials with the same seed keep the first ones.
    assert hp.balanced_answers(9, np.random.default_rng(7))[:6] == answers
    assert hp.balanced_answers(4, np.random.default_rng(7)) == answers[:4]


def test_a_wrong_answer_is_refused():
    for bad in (0, 4):
        with pytest.raises(ValueError, match="answer must be 1, 2 or 3"):
            hp.antiphase_trial(bad, np.random.default_rng(0))
        with pytest.raises(ValueError, match="answer must be 1, 2 or 3"):
            hp.huggins_trial(bad, np.random.default_rng(0))


def test_the_wav_file_holds_the_signal_in_16_bit_stereo():
    signal = hp.antiphase_trial(3, np.random.default_rng(8))
    data = hp.wav_bytes(signal)
    assert data[:4] == b"RIFF" and data[8:12] == b"WAVE"
    decoded, rate = hp.wav_signal(data)
    assert rate == RATE and decoded.shape == signal.shape
    assert np.max(np.abs(decoded - signal)) < 1 / 32767
    # The antiphase survives the file.
    parts = intervals(decoded)
    assert sum(np.allclose(p[:, 0], -p[:, 1], atol=1e-4) for p in parts) == 1


def test_a_signal_that_clips_or_is_not_stereo_is_refused():
    with pytest.raises(ValueError, match="clips"):
        hp.wav_bytes(np.full((10, 2), 1.5))
    with pytest.raises(ValueError, match="stereo"):
        hp.wav_bytes(np.zeros(10))
