"""Step 22: one annotator's cue per step and object, and p_C as the mean over cue annotators."""

import pytest

from modeling.engine.cues import CueInterval, cue_distributions, cue_status

STEPS = [(0.0, 1.0), (1.0, 2.5), (2.5, 4.0)]


def test_gesture_wins_over_gaze_and_an_interval_counts_in_every_step_it_overlaps():
    marked = [
        CueInterval("k", "tube", "gaze", 0.5, 2.0),
        CueInterval("k", "tube", "gesture", 1.2, 1.4),
    ]
    assert [cue_status(marked, "tube", s, e) for s, e in STEPS] == ["gaze", "gesture", "none"]
    assert cue_status(marked, "cup", 0.0, 4.0) == "none"


def test_touching_a_step_boundary_is_no_overlap():
    marked = [CueInterval("k", "tube", "gaze", 1.0, 2.5)]
    assert [cue_status(marked, "tube", s, e) for s, e in STEPS] == ["none", "gaze", "none"]


def test_p_c_is_the_mean_over_annotators_and_one_who_marked_nothing_counts_as_none():
    marked = [
        CueInterval("a", "tube", "gesture", 0.0, 0.5),
        CueInterval("b", "tube", "gaze", 0.2, 0.3),
    ]
    p = cue_distributions(marked, annotators=["a", "b", "c", "d"], objects=["tube"], steps=STEPS)
    assert p[(1, "tube")] == (0.5, 0.25, 0.25)
    assert p[(2, "tube")] == (1.0, 0.0, 0.0)
    assert cue_distributions([], annotators=[], objects=["tube"], steps=STEPS[:1]) == {
        (1, "tube"): (1.0, 0.0, 0.0)
    }


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("k", "tube", "point", 0.0, 1.0), "kind must be one of gaze, gesture"),
        (("k", "tube", "gaze", 1.0, 1.0), "must end after it starts"),
    ],
)
def test_a_bad_interval_is_refused(args, message):
    with pytest.raises(ValueError, match=message):
        CueInterval(*args)


def test_an_interval_of_someone_not_listed_is_refused():
    with pytest.raises(ValueError, match="not a cue annotator"):
        cue_distributions(
            [CueInterval("x", "tube", "gaze", 0.0, 1.0)],
            annotators=["a"],
            objects=["tube"],
            steps=STEPS,
        )
