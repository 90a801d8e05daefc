"""Reading every interval tier of an ELAN or TextGrid file, for importing cues: good and hostile files."""

import pympi
import pytest
from praatio import textgrid
from praatio.data_classes.interval_tier import IntervalTier
from praatio.data_classes.point_tier import PointTier

from studies.timing_files import (
    MAX_TIERS,
    MAX_TIMING_BYTES,
    Interval,
    TimingRefused,
    tiers_read,
)


def eaf_bytes(tmp_path, tiers: dict[str, list[tuple[int, int, str]]]) -> bytes:
    """Return an ELAN file with the tiers' (start ms, end ms, value) annotations."""
    eaf = pympi.Eaf(author="test")
    eaf.remove_tier("default")
    for name, rows in tiers.items():
        eaf.add_tier(name)
        for start, end, value in rows:
            eaf.add_annotation(name, start, end, value)
    path = tmp_path / "cues.eaf"
    eaf.to_file(str(path))
    return path.read_bytes()


def textgrid_bytes(tmp_path, tiers, points=None) -> bytes:
    grid = textgrid.Textgrid(minTimestamp=0.0, maxTimestamp=10.0)
    for name, rows in tiers.items():
        grid.addTier(IntervalTier(name, rows, 0.0, 10.0))
    for name, rows in (points or {}).items():
        grid.addTier(PointTier(name, rows, 0.0, 10.0))
    path = tmp_path / "cues.TextGrid"
    grid.save(str(path), format="long_textgrid", includeBlankSpaces=True)
    return path.read_bytes()


def test_an_eaf_gives_every_tier_with_its_intervals_in_order(tmp_path):
    data = eaf_bytes(
        tmp_path,
        {"gaze": [(2500, 3000, "tube"), (500, 1250, " holder ")], "gesture": [(100, 900, "tube")]},
    )
    tiers = tiers_read(data=data, name="session.eaf")
    assert [t.name for t in tiers] == ["gaze", "gesture"]
    assert tiers[0].intervals == (Interval(0.5, 1.25, "holder"), Interval(2.5, 3.0, "tube"))
    assert tiers[0].values == ["holder", "tube"]
    assert tiers[1].intervals == (Interval(0.1, 0.9, "tube"),)


def test_an_eaf_reference_tier_takes_its_parents_times(tmp_path):
    eaf = pympi.Eaf(author="test")
    eaf.remove_tier("default")
    eaf.add_tier("gesture")
    eaf.add_annotation("gesture", 1000, 2000, "point")
    eaf.add_linguistic_type("target", "Symbolic_Association")
    eaf.add_tier("target", ling="target", parent="gesture")
    eaf.add_ref_annotation("target", "gesture", 1500, "tube")
    path = tmp_path / "ref.eaf"
    eaf.to_file(str(path))
    tiers = {t.name: t for t in tiers_read(data=path.read_bytes(), name="ref.eaf")}
    assert tiers["target"].intervals == (Interval(1.0, 2.0, "tube"),)


def test_a_textgrid_gives_its_interval_tiers_and_leaves_out_point_tiers(tmp_path):
    data = textgrid_bytes(
        tmp_path,
        {"gaze": [(1.0, 2.0, "tube"), (3.0, 4.5, "")], "hands": [(0.5, 1.5, "holder")]},
        points={"clicks": [(2.0, "x")]},
    )
    tiers = tiers_read(data=data, name="take.TextGrid")
    assert [t.name for t in tiers] == ["gaze", "hands"]
    assert tiers[0].intervals == (Interval(1.0, 2.0, "tube"),)  # the empty interval is no cue


def test_a_utf16_textgrid_as_praat_writes_it_is_read(tmp_path):
    text = textgrid_bytes(tmp_path, {"gaze": [(1.0, 2.0, "tübe")]}).decode("utf-8")
    tiers = tiers_read(data=text.encode("utf-16"), name="take.textgrid")
    assert tiers[0].intervals == (Interval(1.0, 2.0, "tübe"),)


HOSTILE_EAF = {
    "entities": (
        b'<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 '
        b'"&lol;&lol;&lol;&lol;">]><ANNOTATION_DOCUMENT>&lol2;</ANNOTATION_DOCUMENT>',
        "declares a document type or entities",
    ),
    "external entity": (
        b'<?xml version="1.0"?><!doctype x [<!entity e SYSTEM "file:///etc/passwd">]><x>&e;</x>',
        "declares a document type or entities",
    ),
    "utf-16 hiding a declaration": (
        '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE x [<!ENTITY e "e">]><x>&e;</x>'.encode(
            "utf-16"
        ),
        "not UTF-8 text",
    ),
    "not xml": (b"\x89PNG\r\n\x1a\n rest of a picture", "not an ELAN .eaf file it can read"),
    "truncated": (b'<?xml version="1.0"?><ANNOTATION_DOCUMENT><TIER', "not an ELAN .eaf file"),
}


@pytest.mark.parametrize("case", HOSTILE_EAF)
def test_a_hostile_or_damaged_eaf_is_refused_with_a_reason(case):
    data, message = HOSTILE_EAF[case]
    with pytest.raises(TimingRefused, match=message):
        tiers_read(data=data, name="cues.eaf")


def test_a_file_too_large_or_of_another_kind_is_refused_before_it_is_read():
    with pytest.raises(TimingRefused, match="larger than 5 MB"):
        tiers_read(data=b" " * (MAX_TIMING_BYTES + 1), name="cues.eaf")
    with pytest.raises(TimingRefused, match=r"a Praat \.TextGrid or an ELAN \.eaf"):
        tiers_read(data=b"gaze\t1\t2\ttube\n", name="cues.csv")


def test_a_textgrid_that_is_text_but_no_textgrid_is_refused(tmp_path):
    with pytest.raises(TimingRefused, match="not a Praat TextGrid it can read"):
        tiers_read(data=b"File type = nonsense\nxmin = what\n", name="cues.TextGrid")


def test_an_annotation_without_a_finite_time_is_refused(tmp_path):
    # praatio reads TextGrids written as JSON too, and JSON's reader takes NaN.
    grid = (
        '{"xmin": 0, "xmax": 10, "tiers": [{"class": "IntervalTier", "name": "gaze", '
        '"xmin": 0, "xmax": 10, "entries": [[1, NaN, "tube"]]}]}'
    )
    with pytest.raises(TimingRefused, match="“tube” of the tier “gaze” has no finite time"):
        tiers_read(data=grid.encode(), name="cues.TextGrid")
    text = textgrid_bytes(tmp_path, {"gaze": [(1.0, 2.0, "tube")]}).decode("utf-8")
    with pytest.raises(TimingRefused, match="not a Praat TextGrid it can read"):
        tiers_read(data=text.replace("xmax = 2 ", "xmax = nan ", 1).encode(), name="c.TextGrid")


def test_an_eaf_annotation_of_no_duration_is_refused(tmp_path):
    data = eaf_bytes(tmp_path, {"gaze": [(1000, 2000, "tube")]})
    data = data.replace(b'TIME_VALUE="2000"', b'TIME_VALUE="1000"')
    with pytest.raises(TimingRefused, match="“tube” of the tier “gaze” ends before it starts"):
        tiers_read(data=data, name="cues.eaf")


def test_an_eaf_annotation_before_zero_is_refused(tmp_path):
    data = eaf_bytes(tmp_path, {"gaze": [(1000, 2000, "tube")]})
    data = data.replace(b'TIME_VALUE="1000"', b'TIME_VALUE="-1000"')
    with pytest.raises(TimingRefused, match="starts before 0 s"):
        tiers_read(data=data, name="cues.eaf")


def test_too_many_tiers_or_too_long_a_value_is_refused(tmp_path):
    many = eaf_bytes(tmp_path, {f"t{n}": [(0, 10, "x")] for n in range(MAX_TIERS + 1)})
    with pytest.raises(TimingRefused, match=f"more than {MAX_TIERS} tiers"):
        tiers_read(data=many, name="cues.eaf")
    long = eaf_bytes(tmp_path, {"gaze": [(0, 10, "x" * 201)]})
    with pytest.raises(TimingRefused, match="longer than 200 characters"):
        tiers_read(data=long, name="cues.eaf")


def test_a_file_without_any_annotated_interval_is_refused(tmp_path):
    with pytest.raises(TimingRefused, match="no tier with an annotated interval"):
        tiers_read(data=eaf_bytes(tmp_path, {"gaze": []}), name="cues.eaf")
