"""ARPAbet: what the lexicon accepts, espeak-ng's suggestion, and what the dictionary knows."""
# The IPA symbols are meant: they are what espeak-ng writes.
# ruff: noqa: RUF001

import pytest

from studies.pronunciations import (
    PronunciationError,
    ipa_to_arpabet,
    pronunciation_clean,
    pronunciation_suggest,
    pronunciations_of,
    words_unknown,
)
from tests.speech import espeak_ng


@pytest.mark.parametrize(
    ("text", "clean"),
    [("s p r aa1 k ah0 t", "S P R AA1 K AH0 T"), ("T,UW,B", "T UW B"), ("  HH  AY ", "HH AY")],
)
def test_arpabet_is_cleaned(text, clean):
    assert pronunciation_clean(text) == clean


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "Write the phones separated by spaces"),
        ("T OH B", "Not ARPAbet phones of the model: OH"),
        ("T1 UW B", "Not ARPAbet phones of the model: T1"),  # only vowels carry stress
        ("AA3", "Not ARPAbet phones of the model: AA3"),
        ("tʊb", "Not ARPAbet phones"),
        (" ".join(["AA"] * 41), "At most 40 phones"),
    ],
)
def test_bad_arpabet_is_refused_with_the_reason(text, message):
    with pytest.raises(PronunciationError, match=message):
        pronunciation_clean(text)


def test_ipa_maps_to_arpabet_with_stress():
    # espeak-ng's IPA for "sprocket", "butter" and "church" (US English voice).
    assert ipa_to_arpabet("spɹˈɑːkɪt") == "S P R AA1 K IH0 T"
    assert ipa_to_arpabet("bˈʌɾɚ") == "B AH1 T ER0"
    assert ipa_to_arpabet("tʃˈɜːtʃ") == "CH ER1 CH"


def test_espeak_suggests_a_pronunciation_the_lexicon_accepts():
    espeak_ng()
    suggestion = pronunciation_suggest("Zorbly")
    assert suggestion == "Z OW1 R B L IY0"
    assert pronunciation_clean(suggestion) == suggestion


def test_the_lexicon_comes_before_the_dictionary_and_hyphens_join_parts():
    assert pronunciations_of("tube", {})[0] == "T UW B"
    assert pronunciations_of("tube", {"tube": "T Y UW1 B"}) == ("T Y UW B",)
    assert pronunciations_of("yellow-green", {}) == ("Y EH L OW G R IY N",)
    assert pronunciations_of("Tobii", {}) == ()
    assert words_unknown(["Tobii", "the", "gizmo-tube", "zorbly’s"], {}) == ["tobii", "zorbly's"]
