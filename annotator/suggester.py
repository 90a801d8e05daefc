"""Find likely mentions in an utterance by string matching, for one annotator (no I/O)."""

import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field


def _words(text: str) -> frozenset[str]:
    return frozenset(text.split())


# Linking these is the judgment a Givenness study measures, so they are never suggested, nor
# learned from, alone or as the head or determiner of a phrase.
PRONOUNS_AND_DEMONSTRATIVES = _words(
    """
    it its itself that this these those they them their theirs themselves one ones
    here there he him his himself she her hers herself you your yours yourself
    i me my mine myself we us our ours ourselves what which who whom whose
    something anything everything nothing someone anyone everyone
    """
)
POSSESSIVE_AND_DEMONSTRATIVE = _words(
    "this that these those its his her their my your our whose which what"
)
# Words that open a noun phrase and are part of its span.
DETERMINERS = _words("the a an another two three four both each every all some any no other")
# Words that never sit inside a noun phrase, so a phrase's left edge stops before them.
BOUNDARIES = _words(
    """
    and or but with in on at to into onto from of for by through until then than as so if
    is are was were be been being am do does did put take push hold open insert stick lead
    look show must should can could will would not
    """
)
ORDINALS = {
    "first": "1", "one": "1", "second": "2", "two": "2", "third": "3", "three": "3",
    "fourth": "4", "four": "4", "fifth": "5", "five": "5",
}  # fmt: skip
# The longest phrase suggested: a determiner, three modifiers and the head.
MAX_WORDS = 5

WORD = re.compile("[^\\W_][\\w'\u2019-]*", re.UNICODE)


@dataclass(frozen=True)
class Token:
    start: int
    end: int
    text: str

    @property
    def word(self) -> str:
        return normalise_word(self.text)


@dataclass(frozen=True)
class Named:
    """A scene object as the suggester sees it: its id, label and aliases."""

    id: int
    label: str
    aliases: Sequence[str] = ()


@dataclass(frozen=True)
class Suggestion:
    start: int
    end: int
    text: str
    objects: tuple[int, ...]
    score: float
    source: str  # "yours" (the annotator's own links), "alias" or "label"


@dataclass
class Lexicon:
    """What one annotator's links and the objects' names say about words and objects."""

    phrases: dict[str, Counter] = field(default_factory=dict)
    heads: dict[str, Counter] = field(default_factory=dict)
    names: dict[str, Counter] = field(default_factory=dict)
    name_heads: set[str] = field(default_factory=set)
    name_phrases: dict[str, Counter] = field(default_factory=dict)
    alias_phrases: set[str] = field(default_factory=set)


def normalise_word(word: str) -> str:
    """Return word lower-cased, with a regular English plural made singular."""
    word = word.lower().replace("\u2019", "'")
    if len(word) > 4 and word.endswith("ies"):
        return word[:-3] + "y"
    if len(word) > 4 and word.endswith(("xes", "ches", "shes", "sses")):
        return word[:-2]
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        return word[:-1]
    return word


def tokenise(text: str) -> list[Token]:
    """Return the words of text with their offsets (code points, as Python counts them)."""
    return [Token(m.start(), m.end(), m.group()) for m in WORD.finditer(text)]


def phrase_key(text: str) -> str:
    """Return the form under which two spellings of a phrase are the same words."""
    return " ".join(token.word for token in tokenise(text))


def is_blocked(text: str) -> bool:
    """Return whether a span is a pronoun or demonstrative, or is headed or opened by one."""
    words = [token.text.lower().replace("\u2019", "'") for token in tokenise(text)]
    if not words:
        return True
    return words[0] in PRONOUNS_AND_DEMONSTRATIVES or words[-1] in PRONOUNS_AND_DEMONSTRATIVES


def _content_words(text: str) -> list[str]:
    words = [token.word for token in tokenise(text)]
    return [w for w in words if w not in DETERMINERS and w not in PRONOUNS_AND_DEMONSTRATIVES]


def lexicon_build(
    *, objects: Iterable[Named], links: Iterable[tuple[str, Sequence[int]]]
) -> Lexicon:
    """Learn from the objects' names and one annotator's own (span text, object ids) links."""
    lexicon = Lexicon()
    for obj in objects:
        for source, names in (("label", [obj.label]), ("alias", list(obj.aliases))):
            for name in names:
                key = phrase_key(name)
                if not key or is_blocked(name):
                    continue
                lexicon.name_phrases.setdefault(key, Counter())[(obj.id,)] += 1
                if source == "alias":
                    lexicon.alias_phrases.add(key)
                words = [w for w in _content_words(name) if not w.isdigit()]
                for word in words:
                    lexicon.names.setdefault(word, Counter())[obj.id] += 1
                if words:
                    lexicon.name_heads.add(words[-1])
    for text, object_ids in links:
        if is_blocked(text) or not object_ids:
            continue
        ids = tuple(sorted(object_ids))
        lexicon.phrases.setdefault(phrase_key(text), Counter())[ids] += 1
        words = _content_words(text)
        if words:
            lexicon.heads.setdefault(words[-1], Counter())[ids] += 1
    return lexicon


def _numbered(obj_label_digits: dict[int, set[str]], tokens: Sequence[Token]) -> set[str]:
    return {ORDINALS.get(t.text.lower(), t.text) for t in tokens} & set().union(
        *obj_label_digits.values()
    )


def _best(counts: Counter) -> tuple[tuple[int, ...], float]:
    """Return the most frequent object set (ties: the smallest ids) and its share."""
    ids, n = min(counts.items(), key=lambda item: (-item[1], item[0]))
    return ids, n / sum(counts.values())


def _rank(
    tokens: Sequence[Token], lexicon: Lexicon, digits: dict[int, set[str]]
) -> tuple[tuple[int, ...], float, str] | None:
    """Return the likeliest objects of a phrase, its score and what it was learned from."""
    key = " ".join(t.word for t in tokens)
    content = [t.word for t in tokens if t.word not in DETERMINERS]
    if key in lexicon.phrases:
        ids, share = _best(lexicon.phrases[key])
        return ids, share, "yours"
    head = content[-1] if content else ""
    numbers = _numbered(digits, tokens)
    numbered = sorted(
        object_id
        for object_id in lexicon.names.get(head, Counter())
        if numbers & digits.get(object_id, set())
    )
    if len(numbered) == 1:
        # "the second tube" names Tube 2 whatever was linked to "the tube" before.
        return (numbered[0],), 0.6, "label"
    if head in lexicon.heads:
        ids, share = _best(lexicon.heads[head])
        return ids, 0.8 * share, "yours"
    if key in lexicon.name_phrases or " ".join(content) in lexicon.name_phrases:
        found = key if key in lexicon.name_phrases else " ".join(content)
        ids, share = _best(lexicon.name_phrases[found])
        return ids, 0.7 * share, "alias" if found in lexicon.alias_phrases else "label"
    if head in lexicon.names:
        candidates = lexicon.names[head]
        # The objects sharing the most words with the phrase.
        scores = Counter()
        for object_id in candidates:
            words = sum(lexicon.names.get(w, Counter()).get(object_id, 0) > 0 for w in content)
            scores[object_id] = words
        top = max(scores.values())
        best = sorted(object_id for object_id, s in scores.items() if s == top)
        alias = any(head in key.split() for key in lexicon.alias_phrases)
        return (best[0],), 0.5 / len(best), "alias" if alias else "label"
    return None


def suggest(
    *,
    text: str,
    lexicon: Lexicon,
    objects: Iterable[Named] = (),
    hidden: Iterable[tuple[int, int]] = (),
) -> list[Suggestion]:
    """Return non-overlapping suggested mentions of text, none overlapping a hidden span."""
    tokens = tokenise(text)
    hidden = list(hidden)
    digits = {
        obj.id: {ORDINALS.get(w.lower(), w) for w in re.findall(r"\w+", obj.label)}
        & set("0123456789")
        for obj in objects
    }
    known = set(lexicon.heads) | lexicon.name_heads
    found: list[Suggestion] = []
    index = 0
    while index < len(tokens):
        token = tokens[index]
        lower = token.text.lower()
        if token.word not in known or lower in PRONOUNS_AND_DEMONSTRATIVES:
            index += 1
            continue
        # The head is the last of a run of known heads: "the tube holder".
        end = index
        while (
            end + 1 < len(tokens)
            and tokens[end + 1].word in known
            and _adjacent(text, tokens[end], tokens[end + 1])
        ):
            end += 1
        start = _left_edge(text, tokens, end)
        if start is None:
            index = end + 1
            continue
        span = tokens[start : end + 1]
        ranked = _rank(span, lexicon, digits)
        first, last = span[0], span[-1]
        overlaps = any(first.start < h_end and h_start < last.end for h_start, h_end in hidden)
        if ranked and not overlaps:
            ids, score, source = ranked
            found.append(
                Suggestion(
                    start=first.start,
                    end=last.end,
                    text=text[first.start : last.end],
                    objects=ids,
                    score=round(score, 3),
                    source=source,
                )
            )
        index = end + 1
    return found


def _adjacent(text: str, left: Token, right: Token) -> bool:
    """Return whether only spaces stand between two words (no comma, no full stop)."""
    return not text[left.end : right.start].strip()


def _left_edge(text: str, tokens: Sequence[Token], head: int) -> int | None:
    """Return the index of a phrase's first word (its determiner), None if it has none."""
    found = None
    for back in range(head - 1, max(-1, head - MAX_WORDS), -1):
        word = tokens[back].text.lower().replace("\u2019", "'")
        if not _adjacent(text, tokens[back], tokens[back + 1]):
            break
        if word in DETERMINERS or (word == "one" and found is None):
            # "the two tubes", "all the tubes", "the one tube": the run of determiners counts.
            found = back if word in DETERMINERS else found
            continue
        if found is not None:
            break
        if word in POSSESSIVE_AND_DEMONSTRATIVE:
            # "that tube", "its holder": what such a phrase points to is the study's judgment.
            return None
        if word in BOUNDARIES or word in PRONOUNS_AND_DEMONSTRATIVES:
            break
    if found is not None:
        return found
    # A name needs no determiner: "Kermit", "Box" written as a name.
    head_token = tokens[head]
    if head_token.text[:1].isupper() and head > 0 and head_token.text.lower() not in DETERMINERS:
        return head
    return None


def span_offsets(text: str, span: str, occurrence: int = 1) -> tuple[int, int]:
    """Return the offsets of the occurrence-th whole-word occurrence of span in text."""
    matches = list(re.finditer(rf"(?<!\w){re.escape(span)}(?!\w)", text))
    if len(matches) < occurrence:
        raise ValueError(f"{span!r} does not occur {occurrence} time(s) in {text!r}")
    match = matches[occurrence - 1]
    return match.start(), match.end()
