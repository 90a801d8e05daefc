"""The words of an utterance's text, with their character offsets: what is aligned and annotated."""

import re
from dataclasses import dataclass

# A word starts with a letter or digit and runs on through letters, digits, apostrophes and
# hyphens ("yellow-green", "it's"): the annotator's suggester reads mentions by the same words.
WORD = re.compile("[^\\W_][\\w'\u2019-]*", re.UNICODE)


@dataclass(frozen=True)
class Token:
    start: int
    end: int
    text: str

    @property
    def spelling(self) -> str:
        """Return the word as a pronunciation dictionary spells it: lower case, straight quote."""
        return dictionary_spelling(self.text)


def dictionary_spelling(word: str) -> str:
    """Return word lower-cased with typographic apostrophes straightened, as dictionaries list it."""
    return word.lower().replace("\u2019", "'").strip("'-")


def tokenise(text: str) -> list[Token]:
    """Return the words of text with their offsets (code points, as Python counts them)."""
    return [Token(m.start(), m.end(), m.group()) for m in WORD.finditer(text)]
