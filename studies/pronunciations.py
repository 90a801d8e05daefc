"""Pronunciations in ARPAbet: the aligner's dictionary, a study's lexicon, espeak-ng's suggestion."""
# The IPA symbols below are meant: they are what espeak-ng writes, not look-alike letters.
# ruff: noqa: RUF001

import functools
import re
import shutil
import subprocess
from collections.abc import Iterable, Mapping

from pocketsphinx import get_model_path

from studies.transcript import dictionary_spelling

# The phones of the US-English acoustic model (CMUdict's set); vowels may carry CMUdict's stress
# digit (0 none, 1 primary, 2 secondary), which the model ignores.
CONSONANTS = frozenset({
    "B", "CH", "D", "DH", "F", "G", "HH", "JH", "K", "L", "M", "N", "NG", "P", "R", "S", "SH",
    "T", "TH", "V", "W", "Y", "Z", "ZH",
})  # fmt: skip
VOWELS = frozenset({
    "AA", "AE", "AH", "AO", "AW", "AY", "EH", "ER", "EY", "IH", "IY", "OW", "OY", "UH", "UW",
})  # fmt: skip
PHONES = CONSONANTS | VOWELS
EXAMPLE = "sprocket: S P R AA1 K AH0 T"
MAX_PHONES = 40
_PHONE = re.compile(r"([A-Z]+)([012]?)")
ESPEAK_SECONDS = 10

# espeak-ng's IPA (US English voice) to ARPAbet, longest symbols first; a stress mark gives
# its stress to the next vowel.
_IPA = {
    "aɪ": "AY", "aʊ": "AW", "eɪ": "EY", "oʊ": "OW", "ɔɪ": "OY", "tʃ": "CH", "dʒ": "JH",
    "ɑː": "AA", "ɑ": "AA", "ɒ": "AA", "æ": "AE", "a": "AE", "ʌ": "AH", "ɐ": "AH", "ə": "AH",
    "ɔː": "AO", "ɔ": "AO", "ɛ": "EH", "e": "EH", "ɜː": "ER", "ɜ": "ER", "ɝ": "ER", "ɚ": "ER",
    "ɪ": "IH", "ᵻ": "IH", "iː": "IY", "i": "IY", "o": "OW", "ʊ": "UH", "uː": "UW", "u": "UW",
    "b": "B", "d": "D", "ð": "DH", "f": "F", "ɡ": "G", "g": "G", "h": "HH", "k": "K",
    "l": "L", "m": "M", "n": "N", "ŋ": "NG", "p": "P", "ɹ": "R", "r": "R", "s": "S",
    "ʃ": "SH", "t": "T", "θ": "TH", "v": "V", "w": "W", "j": "Y", "z": "Z", "ʒ": "ZH",
    "ɾ": "T", "ʔ": "T", "x": "K", "n̩": "AH0 N", "l̩": "AH0 L", "m̩": "AH0 M",
}  # fmt: skip
_IPA_LONGEST = sorted(_IPA, key=len, reverse=True)
_STRESS = {"ˈ": "1", "ˌ": "2"}


class PronunciationError(ValueError):
    """A pronunciation that is not ARPAbet of the model's phones; the message says why."""


def pronunciation_clean(text: str) -> str:
    """Return text as the model's ARPAbet (upper case, one space apart), or raise PronunciationError."""
    phones = text.replace(",", " ").upper().split()
    if not phones:
        raise PronunciationError(f"Write the phones separated by spaces, e.g. {EXAMPLE}.")
    if len(phones) > MAX_PHONES:
        raise PronunciationError(f"At most {MAX_PHONES} phones.")
    unknown = []
    for phone in phones:
        match = _PHONE.fullmatch(phone)
        if match is None or match.group(1) not in PHONES:
            unknown.append(phone)
        elif match.group(2) and match.group(1) not in VOWELS:
            unknown.append(phone)  # only vowels carry stress
    if unknown:
        raise PronunciationError(
            f"Not ARPAbet phones of the model: {', '.join(unknown)}. Use "
            f"{' '.join(sorted(PHONES))}, a vowel optionally with stress 0, 1 or 2 "
            f"(e.g. {EXAMPLE})."
        )
    return " ".join(phones)


def model_phones(pronunciation: str) -> str:
    """Return an ARPAbet pronunciation without stress digits, as the acoustic model reads it."""
    return " ".join(_PHONE.fullmatch(p).group(1) for p in pronunciation.split())


@functools.cache
def dictionary() -> Mapping[str, tuple[str, ...]]:
    """Return the aligner's US-English dictionary: each word's pronunciations, usual one first."""
    words: dict[str, list[str]] = {}
    with open(get_model_path("en-us/cmudict-en-us.dict"), encoding="utf-8") as lines:
        for line in lines:
            word, _, phones = line.strip().partition(" ")
            if word:
                words.setdefault(word.split("(")[0], []).append(phones.strip())
    return {word: tuple(variants) for word, variants in words.items()}


def pronunciations_of(word: str, lexicon: Mapping[str, str]) -> tuple[str, ...]:
    """Return how word may be pronounced: the study's lexicon, else the dictionary, else its parts'.

    A hyphenated word the dictionary lacks ("yellow-green") is its parts said one after another,
    each in its usual pronunciation. Empty when nothing pronounces it.
    """
    spelling = dictionary_spelling(word)
    if spelling in lexicon:
        return (model_phones(lexicon[spelling]),)
    known = dictionary().get(spelling, ())
    if known or "-" not in spelling:
        return known
    parts = [pronunciations_of(part, lexicon) for part in spelling.split("-") if part]
    if not parts or not all(parts):
        return ()
    return (" ".join(variants[0] for variants in parts),)


def words_unknown(words: Iterable[str], lexicon: Mapping[str, str]) -> list[str]:
    """Return the spellings of words neither the lexicon nor the dictionary pronounces, sorted."""
    return sorted({dictionary_spelling(w) for w in words if not pronunciations_of(w, lexicon)})


def espeak_path() -> str | None:
    """Return espeak-ng's path, or None when it is not installed (then nothing is suggested)."""
    return shutil.which("espeak-ng")


def pronunciation_suggest(word: str) -> str:
    """Return an ARPAbet suggestion for word from espeak-ng's phonemes, or "" without espeak-ng."""
    espeak = espeak_path()
    spelling = dictionary_spelling(word)
    if espeak is None or not spelling:
        return ""
    try:
        result = subprocess.run(
            [espeak, "-q", "--ipa", "-v", "en-us", "--", spelling],
            capture_output=True,
            text=True,
            timeout=ESPEAK_SECONDS,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return ipa_to_arpabet(result.stdout)


def ipa_to_arpabet(ipa: str) -> str:
    """Return espeak-ng's IPA as ARPAbet with CMUdict's stress digits; unknown symbols are left out."""
    phones: list[str] = []
    stress = "0"
    position = 0
    text = ipa.strip().replace("\u200d", "")
    while position < len(text):
        char = text[position]
        if char in _STRESS:
            stress = _STRESS[char]
            position += 1
            continue
        symbol = next((s for s in _IPA_LONGEST if text.startswith(s, position)), None)
        if symbol is None:
            position += 1  # a length mark, a space, a symbol with no ARPAbet phone
            continue
        position += len(symbol)
        for phone in _IPA[symbol].split():
            if phone in VOWELS:
                phones.append(phone + stress)
                stress = "0"
            elif phone == "R" and phones and phones[-1][:2] == "ER":
                continue  # r-coloured vowel then ɹ: CMUdict writes ER once
            else:
                phones.append(phone)
    return " ".join(phones)
