"""Study bundles: a folder with study.json and the media files, exported and imported whole."""

import json
import os
import shutil
import stat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from django.contrib.auth.models import AbstractBaseUser
from django.core.files.base import ContentFile
from django.db import transaction
from django.db.models import Model
from jsonschema import Draft202012Validator, validators

from core.bodies import BodyError, decode_json
from modeling.engine.problems import Problems
from studies import alignment
from studies.audio import MAX_AUDIO_BYTES, AudioError, audio_duration
from studies.images import MAX_IMAGE_BYTES, ImageError, image_check
from studies.lexicon import LexiconRefused, lexicon_word_checked
from studies.memberships import study_owner_give
from studies.models import (
    DistractorScene,
    LexiconEntry,
    Monologue,
    ProbePoint,
    Recording,
    Scene,
    SceneObject,
    Study,
    Utterance,
)
from studies.pronunciations import PronunciationError, pronunciation_clean
from studies.steps import inner_word_ends, probe_offsets
from studies.timing_files import MAX_TIMING_BYTES, TimingRefused
from studies.validators import (
    RESERVED_STUDY_SLUGS,
    SLUG_RE,
    alias_list,
    alias_problems,
    field_problems,
    polygon_problems,
)

SCHEMA = "givenness.study/1"
MANIFEST = "study.json"
# The manifest holds texts and coordinates; its media are separate files.
MAX_MANIFEST_BYTES = 5 * 1024 * 1024


class BundleError(Problems):
    """A bundle that cannot be imported; problems holds one line per fault."""


def study_to_dict(study: Study) -> dict[str, Any]:
    """Return the study's material as the JSON-safe manifest of a bundle."""
    objects = list(study.scene_objects.order_by("order"))
    monologues = list(study.monologues.order_by("order").prefetch_related("utterances"))
    probes = probe_offsets(study=study)
    scene = getattr(study, "scene", None)
    return {
        "schema": SCHEMA,
        "study": {
            "slug": study.slug,
            "title": study.title,
            "description": study.description,
            "consent_text": study.consent_text,
            "guidelines": study.guidelines,
        },
        "scene": (
            {
                "image": _media_name("scene", scene.image.name),
                "width": scene.width,
                "height": scene.height,
            }
            if scene
            else None
        ),
        "objects": [
            {
                "slug": o.slug,
                "label": o.label,
                "colour": o.colour,
                "order": o.order,
                "aliases": alias_list(o.aliases),
            }
            for o in objects
        ],
        "hotspots": {o.slug: [list(point) for point in o.polygon] for o in objects},
        "monologues": [
            {
                "slug": m.slug,
                "title": m.title,
                "description": m.description,
                "order": m.order,
                **_recording_entry(m),
                "utterances": [
                    {
                        "order": u.order,
                        "text": u.text,
                        "audio": (
                            _media_name(f"audio/{m.slug}-{u.order}", u.audio.name)
                            if u.audio
                            else None
                        ),
                        # Only where there are some: a bundle of the paper's design is unchanged.
                        **({"probe_points": probes[u.id]} if probes.get(u.id) else {}),
                    }
                    for u in sorted(m.utterances.all(), key=lambda u: u.order)
                ],
            }
            for m in monologues
        ],
        "distractors": [
            {
                "label": d.label,
                "order": d.order,
                "image": _media_name(f"distractors/{d.order}", d.image.name),
            }
            for d in study.distractors.order_by("order")
        ],
        "lexicon": _lexicon_entries(study),
    }


def _recording_entry(monologue: Monologue) -> dict[str, Any]:
    """Return a monologue's recording and timing entries: its file, and a TextGrid when aligned."""
    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is None:
        return {}
    entry: dict[str, Any] = {
        "recording": _media_name(f"recordings/{monologue.slug}", recording.file.name)
    }
    if recording.is_finished:
        entry["timing"] = f"media/timing/{monologue.slug}.TextGrid"
    return entry


def _lexicon_entries(study: Study) -> list[dict[str, str]]:
    return [
        {"word": e.word, "pronunciation": e.pronunciation}
        for e in LexiconEntry.objects.filter(study=study).order_by("word")
    ]


def _media_name(stem: str, stored_name: str) -> str:
    return f"media/{stem}{PurePosixPath(stored_name).suffix.lower()}"


def study_export(*, study: Study, directory: Path) -> Path:
    """Write study as a bundle into directory (created if needed) and return the manifest."""
    manifest = study_to_dict(study)
    directory = Path(directory)
    (directory / "media").mkdir(parents=True, exist_ok=True)
    files = []
    if manifest["scene"]:
        files.append((manifest["scene"]["image"], study.scene.image))
    for monologue, entry in zip(
        study.monologues.order_by("order"), manifest["monologues"], strict=True
    ):
        for utterance, u_entry in zip(
            monologue.utterances.order_by("order"), entry["utterances"], strict=True
        ):
            if u_entry["audio"]:
                files.append((u_entry["audio"], utterance.audio))
        if entry.get("recording"):
            files.append((entry["recording"], monologue.recording.file))
        if entry.get("timing"):
            data, _ = alignment.timing_export(monologue=monologue, kind="textgrid")
            target = directory / entry["timing"]
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
    for distractor, entry in zip(
        study.distractors.order_by("order"), manifest["distractors"], strict=True
    ):
        files.append((entry["image"], distractor.image))
    for relative, field_file in files:
        target = directory / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        with field_file.open("rb") as source, target.open("wb") as sink:
            shutil.copyfileobj(source, sink)
    path = directory / MANIFEST
    path.write_text(json.dumps(manifest, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


# The manifest's shape, declared: types, required keys, non-empty texts, positive orders, slugs
# and file paths. Each rule carries the problem it reports ("message", formatted with the
# offending value and its type) and where ("up" drops that many steps of the value's path,
# "down" names a key below it). What depends on the database (column limits, existing slugs),
# on other values (orders 1..n, duplicates, probe points at word ends, polygons) or on the files
# themselves stays in the reader below, with the validators the builder's forms share.


def _rule(message: str, *, up: int = 0, down: str = "", **keywords: Any) -> dict[str, Any]:
    return {**keywords, "message": message, "up": up, "down": down}


def _type_rule(key: str) -> dict[str, Any]:
    message = f"'{key}' must be a string, not {{type}}"
    return _rule(message, up=1, type="string", missing=f"'{key}' is missing")


def _text_rules(model: type[Model], key: str) -> tuple[dict, list[dict]]:
    """Return the property schema of a text field and its required rule if it needs a value."""
    if model._meta.get_field(key).blank:
        return _type_rule(key), []
    empty = _rule(f"'{key}' must not be empty", up=1, pattern=r"\S")
    return {"allOf": [_type_rule(key), empty]}, [_rule(f"'{key}' is missing", required=[key])]


def _record(
    model: type[Model],
    *,
    texts: Sequence[str] = (),
    integers: Sequence[str] = (),
    slug: bool = False,
    **properties: dict[str, Any],
) -> dict[str, Any]:
    """Return the schema of one entry stored as a row of model."""
    required: list[dict] = []
    for key in (*texts, *(["slug"] if slug else [])):
        properties[key], needed = _text_rules(model, key)
        required += needed
    if slug:
        pattern = _rule(
            "slug {value!r} may hold only a-z, 0-9, '-' and '_'",
            up=1,
            pattern=r"\A\Z|" + SLUG_RE.pattern,
        )
        properties["slug"] = {"allOf": [properties["slug"], pattern]}
    for key in integers:
        message = f"'{key}' must be a positive integer, not {{value!r}}"
        properties[key] = _rule(message, up=1, type="integer", minimum=1)
        required.append(_rule(message.format(value=None), required=[key]))
    return {"type": "object", "properties": properties, "allOf": required}


def _list_of(schema: dict[str, Any], message: str = "must be a list of objects") -> dict:
    return {
        "allOf": [_rule(message, type="array")],
        "items": {"allOf": [_rule(message, up=1, type="object"), schema]},
    }


def _path(message: str, *, up: int = 0, down: str = "", optional: bool = False) -> dict:
    """Return the rule of a file path; an optional one may be left out, null or empty."""
    rule = _rule(message, up=up, down=down, type="string", minLength=1)
    if not optional:
        return rule
    return {"if": {"not": {"enum": [None, "", 0, False, [], {}]}}, "then": rule}


PATH_REQUIRED = "a file path is required, not {value!r}"
PROBE_POINTS_LIST = "'probe_points' must be a list of character offsets"
ENVELOPE_SCHEMA = _rule(
    "the top level must be an object",
    type="object",
    properties={
        "schema": _rule(f"expected {SCHEMA!r}, found {{value!r}}", const=SCHEMA),
    },
    allOf=[
        _rule(f"expected {SCHEMA!r}, found None", down="schema", required=["schema"]),
    ],
)


def _manifest_schema() -> dict[str, Any]:
    """Return the schema of study.json but for the study's own fields."""
    utterance = _record(
        Utterance,
        texts=["text"],
        integers=["order"],
        audio=_path(PATH_REQUIRED, optional=True),
        probe_points={
            "allOf": [_rule(PROBE_POINTS_LIST, up=1, type="array")],
            "items": _rule(PROBE_POINTS_LIST, up=2, type="integer"),
        },
    )
    utterances = "'utterances' must be a non-empty list"
    monologue = _record(
        Monologue,
        texts=["title", "description"],
        integers=["order"],
        slug=True,
        utterances={
            "allOf": [_rule(utterances, up=1, type="array", minItems=1)],
            "items": {"allOf": [_rule("must be an object", type="object"), utterance]},
        },
        recording=_path(PATH_REQUIRED, optional=True),
        timing=_path(PATH_REQUIRED, optional=True),
    )
    monologue["allOf"].append(_rule(utterances, required=["utterances"]))
    aliases = "'aliases' must be a list of strings"
    scene_object = _record(
        SceneObject,
        texts=["label", "colour"],
        integers=["order"],
        slug=True,
        aliases={
            "allOf": [_rule(aliases, up=1, type="array")],
            "items": {
                "allOf": [
                    _rule(aliases, up=2, type="string"),
                    _rule("an alias must not hold a comma", up=2, pattern=r"\A[^,]*\Z"),
                ]
            },
        },
    )
    distractor = _record(
        DistractorScene, texts=["label"], integers=["order"], image=_path(PATH_REQUIRED, up=1)
    )
    distractor["allOf"].append(_rule(PATH_REQUIRED.format(value=None), required=["image"]))
    scene = "must be an object with an 'image'"
    return {
        "type": "object",
        "properties": {
            # Its fields are checked on their own (_STUDY_VALIDATORS), as if it were {} when
            # it is not an object, so that each missing field is reported as well.
            "study": _rule("must be an object", type="object"),
            "scene": {
                "allOf": [
                    _rule(scene, type="object"),
                    _rule(PATH_REQUIRED.format(value=None), down="image", required=["image"]),
                ],
                "properties": {"image": _path(PATH_REQUIRED)},
            },
            "objects": _list_of(scene_object),
            "hotspots": _rule("must be an object mapping object slugs to polygons", type="object"),
            "monologues": _list_of(monologue),
            "distractors": _list_of(distractor),
            "lexicon": {
                "allOf": [_rule("must be a list of {{word, pronunciation}}", type="array")],
                "items": _rule("must be an object", type="object"),
            },
        },
        "allOf": [
            _rule("must be an object", down="study", required=["study"]),
            _rule(scene, down="scene", required=["scene"]),
        ],
    }


def _integer_only(checker, instance: object) -> bool:
    # JSON Schema counts 2.0 as an integer; an order or an offset must be written as one.
    return isinstance(instance, int) and not isinstance(instance, bool)


_Validator = validators.extend(
    Draft202012Validator,
    type_checker=Draft202012Validator.TYPE_CHECKER.redefine("integer", _integer_only),
)
ENVELOPE_VALIDATOR = _Validator(ENVELOPE_SCHEMA)
MANIFEST_VALIDATOR = _Validator(_manifest_schema())
# A slug given on import replaces the manifest's own, which is then not checked.
_STUDY_TEXTS = ["title", "description", "consent_text", "guidelines"]
_STUDY_VALIDATORS = {
    given: _Validator(_record(Study, texts=_STUDY_TEXTS, slug=not given)) for given in (False, True)
}
_SLUG_VALIDATOR = _Validator(_record(Study, slug=True))


def _where(path: Sequence[str | int]) -> str:
    where = ""
    for step in path:
        where += f"[{step}]" if isinstance(step, int) else f".{step}" if where else step
    return where


def schema_problems(
    validator: Draft202012Validator, instance: object, *, at: Sequence[str | int] = ()
) -> list[tuple[str, str]]:
    """Return (where, message) of each rule of the schema that instance (found at at) breaks."""
    found: dict[tuple[str, str], None] = {}
    for error in validator.iter_errors(instance):
        rule = error.schema
        if "message" not in rule:
            continue  # a grouping schema: the rule under it that failed reports itself
        path = [*at, *error.absolute_path]
        path = path[: len(path) - rule["up"]] + ([rule["down"]] if rule["down"] else [])
        value = error.instance
        if value is None and "missing" in rule:
            message = rule["missing"]
        else:
            message = rule["message"].format(value=value, type=type(value).__name__)
        found[(_where(path), message)] = None
    return list(found)


@dataclass
class _Checker:
    """Collect the problems of one manifest, each prefixed with where it was found."""

    directory: Path
    problems: list[str]

    def add(self, where: str, message: str) -> None:
        self.problems.append(
            f"{MANIFEST}: {where}: {message}" if where else f"{MANIFEST}: {message}"
        )

    def text(self, data: dict, key: str, where: str, model: type[Model]) -> str:
        """Return data[key] (the schema checked its type), reporting what model's field refuses."""
        value = data.get(key)
        if not isinstance(value, str):
            return ""
        if value.strip():
            self.fits(model, key, value, where)
        return value

    def integer(self, data: dict, key: str, where: str, model: type[Model]) -> int | None:
        value = data.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            return None
        return value if self.fits(model, key, value, where) else None

    def slug(self, data: dict, where: str, model: type[Model]) -> str:
        value = data.get("slug")
        if not isinstance(value, str):
            return ""
        if value and SLUG_RE.fullmatch(value):
            self.fits(model, "slug", value, where)
        return value

    def fits(self, model: type[Model], key: str, value: object, where: str) -> bool:
        """Report each reason the database cannot store value in model.key; True if none."""
        problems = field_problems(model, key, value)
        for problem in problems:
            self.add(where, f"'{key}': {problem}")
        return not problems

    def file(self, relative: object, where: str, limit: int) -> bytes | None:
        """Return at most limit + 1 bytes of a regular file inside the bundle, or report why not."""
        if not isinstance(relative, str) or not relative:
            return None  # the schema reported it
        pure = PurePosixPath(relative)
        if "\x00" in relative or pure.is_absolute() or ".." in pure.parts:
            self.add(where, f"{relative!r} must be a path inside the bundle")
            return None
        try:
            return _read_inside(self.directory, relative, limit)
        except _Refused as refusal:
            self.add(where, f"file {relative!r} {refusal}")
            return None

    def image(self, relative: object, where: str) -> tuple[bytes, int, int] | None:
        data = self.file(relative, where, MAX_IMAGE_BYTES)
        if data is None:
            return None
        try:
            width, height = image_check(data, str(relative))
        except ImageError as error:
            self.add(where, str(error))
            return None
        return data, width, height

    def recording(self, relative: object, where: str) -> bytes | None:
        data = self.file(relative, where, alignment.MAX_RECORDING_BYTES)
        if data is None:
            return None
        try:
            alignment.recording_probe(ContentFile(data, name=PurePosixPath(str(relative)).name))
        except alignment.RecordingRefused as error:
            self.add(where, str(error))
            return None
        return data

    def audio(self, relative: object, where: str) -> bytes | None:
        data = self.file(relative, where, MAX_AUDIO_BYTES)
        if data is None:
            return None
        try:
            audio_duration(data, str(relative))
        except AudioError as error:
            self.add(where, str(error))
            return None
        return data


class _Refused(Exception):
    """A bundle path that may not be read; the message completes the sentence after the path."""


def _read_inside(directory: Path, relative: str, limit: int) -> bytes:
    """Return at most limit + 1 bytes of the regular file at relative, resolved inside directory.

    A symbolic link, a hard link or a device could otherwise copy any file the server can
    read into the study's public media.
    """
    try:
        root = directory.resolve(strict=True)
        path = (root / relative).resolve()
    except (OSError, RuntimeError) as error:
        raise _Refused(f"cannot be resolved ({error})") from None
    if not path.is_relative_to(root):
        raise _Refused(
            "leads outside the bundle folder once resolved (a symbolic link?); "
            "copy the file itself into the bundle"
        )
    try:
        found = os.lstat(path)
    except FileNotFoundError:
        raise _Refused("is missing from the bundle") from None
    except OSError as error:
        raise _Refused(f"cannot be read ({error.strerror})") from None
    if not stat.S_ISREG(found.st_mode):
        raise _Refused("is not a regular file")
    if found.st_nlink > 1:
        raise _Refused(
            f"has {found.st_nlink} hard links, so it may be a file from outside the bundle; "
            "copy the file itself into the bundle"
        )
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as error:
        raise _Refused(f"cannot be read ({error.strerror})") from None
    with os.fdopen(descriptor, "rb") as stream:
        opened = os.fstat(stream.fileno())
        if (opened.st_dev, opened.st_ino) != (found.st_dev, found.st_ino):
            raise _Refused("changed while it was being read")
        return stream.read(limit + 1)


def _entries(manifest: dict, key: str) -> list[dict]:
    """Return the list of objects under key, or none when the schema refused its shape."""
    value = manifest.get(key, [])
    if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
        return []
    return value


def _aliases(checker: _Checker, entry: dict, where: str) -> str:
    """Return an object's aliases as the database keeps them; bundles before aliases have none."""
    value = entry.get("aliases", [])
    if not isinstance(value, list) or not all(isinstance(i, str) and "," not in i for i in value):
        return ""  # the schema reported it
    joined = ", ".join(item.strip() for item in value)
    problems = alias_problems(joined) if value else []
    problems = problems or field_problems(SceneObject, "aliases", joined)
    for problem in problems:
        checker.add(where, f"aliases: {problem}")
    return joined


def _probe_points(checker: _Checker, entry: dict, text: str, where: str) -> list[int]:
    """Return an utterance's probe points (offsets at word ends inside it), or note why not."""
    raw = entry.get("probe_points", [])
    allowed = set(inner_word_ends(text))
    if not isinstance(raw, list) or not all(
        isinstance(o, int) and not isinstance(o, bool) for o in raw
    ):
        return []  # the schema reported it
    wrong = [o for o in raw if o not in allowed]
    if wrong:
        checker.add(
            where,
            f"probe points {wrong} are not the end of a word inside the utterance "
            f"(allowed: {sorted(allowed)})",
        )
        return []
    if len(set(raw)) != len(raw):
        checker.add(where, "a probe point is listed twice")
        return []
    return sorted(raw)


def _check_unique(checker: _Checker, values: list, where: str, what: str) -> None:
    seen = set()
    for value in values:
        if value in seen and value not in ("", None):
            checker.add(where, f"duplicate {what} {value!r}")
        seen.add(value)


def bundle_read(*, directory: Path, slug: str | None = None) -> dict[str, Any]:
    """Validate the bundle in directory and return its material, or raise BundleError."""
    directory = Path(directory)
    try:
        raw = _read_inside(directory, MANIFEST, MAX_MANIFEST_BYTES)
    except _Refused as refusal:
        raise BundleError([f"{directory}: {MANIFEST} {refusal}"]) from None
    try:
        manifest = decode_json(raw, max_bytes=MAX_MANIFEST_BYTES)
    except BodyError as error:
        raise BundleError([f"{MANIFEST}: {error}"]) from None
    checker = _Checker(directory, [])
    for where, message in schema_problems(ENVELOPE_VALIDATOR, manifest):
        checker.add(where, message)
    if checker.problems:
        raise BundleError(checker.problems)
    study_data = manifest.get("study")
    if not isinstance(study_data, dict):
        study_data = {}
    for where, message in [
        *schema_problems(MANIFEST_VALIDATOR, manifest),
        *schema_problems(_STUDY_VALIDATORS[slug is not None], study_data, at=["study"]),
    ]:
        checker.add(where, message)
    if slug is not None:
        for _, message in schema_problems(_SLUG_VALIDATOR, {"slug": slug}):
            checker.add("--slug", message)
    study = {
        "slug": checker.slug({"slug": slug}, "--slug", Study)
        if slug is not None
        else checker.slug(study_data, "study", Study),
        **{key: checker.text(study_data, key, "study", Study) for key in _STUDY_TEXTS},
    }
    if study["slug"] in RESERVED_STUDY_SLUGS:
        checker.add("study.slug", f"{study['slug']!r} names a page of the study builder")
    elif study["slug"] and Study.objects.filter(slug=study["slug"]).exists():
        checker.add("study.slug", f"a study with slug {study['slug']!r} already exists")

    scene = None
    scene_data = manifest.get("scene")
    if isinstance(scene_data, dict):
        scene = checker.image(scene_data.get("image"), "scene.image")

    objects = []
    for index, entry in enumerate(_entries(manifest, "objects")):
        where = f"objects[{index}]"
        colour = checker.text(entry, "colour", where, SceneObject)
        objects.append(
            {
                "slug": checker.slug(entry, where, SceneObject),
                "label": checker.text(entry, "label", where, SceneObject),
                "colour": colour,
                "order": checker.integer(entry, "order", where, SceneObject),
                "aliases": _aliases(checker, entry, where),
            }
        )
    if not objects:
        checker.add("objects", "a study needs at least one scene object")
    _check_unique(checker, [o["slug"] for o in objects], "objects", "object slug")
    _check_unique(checker, [o["order"] for o in objects], "objects", "object order")

    hotspots = manifest.get("hotspots", {})
    if not isinstance(hotspots, dict):
        hotspots = {}
    known = {o["slug"] for o in objects}
    for object_slug, polygon in hotspots.items():
        if object_slug not in known:
            checker.add(f"hotspots.{object_slug}", "unknown object: no entry in 'objects'")
        for problem in polygon_problems(polygon):
            checker.add(f"hotspots.{object_slug}", problem)
    for entry in objects:
        if entry["slug"] and entry["slug"] not in hotspots:
            checker.add(f"hotspots.{entry['slug']}", "the object has no hotspot polygon")
        entry["polygon"] = hotspots.get(entry["slug"])

    monologues = []
    for index, entry in enumerate(_entries(manifest, "monologues")):
        where = f"monologues[{index}]"
        utterances = []
        raw_utterances = entry.get("utterances")
        if not isinstance(raw_utterances, list):
            raw_utterances = []
        for u_index, u_entry in enumerate(raw_utterances):
            u_where = f"{where}.utterances[{u_index}]"
            if not isinstance(u_entry, dict):
                continue
            audio = u_entry.get("audio")
            text = checker.text(u_entry, "text", u_where, Utterance)
            utterances.append(
                {
                    "order": checker.integer(u_entry, "order", u_where, Utterance),
                    "text": text,
                    "audio": (audio, checker.audio(audio, f"{u_where}.audio")) if audio else None,
                    "probe_points": _probe_points(checker, u_entry, text, u_where),
                }
            )
        orders = sorted(u["order"] for u in utterances if u["order"] is not None)
        if orders and orders != list(range(1, len(utterances) + 1)):
            checker.add(where, f"utterance orders must be 1..{len(utterances)}, found {orders}")
        recording, timing = entry.get("recording"), entry.get("timing")
        if timing and not recording:
            checker.add(f"{where}.timing", "timing needs the monologue's recording")
        monologues.append(
            {
                "slug": checker.slug(entry, where, Monologue),
                "title": checker.text(entry, "title", where, Monologue),
                "description": checker.text(entry, "description", where, Monologue),
                "order": checker.integer(entry, "order", where, Monologue),
                "utterances": utterances,
                "recording": (
                    (recording, checker.recording(recording, f"{where}.recording"))
                    if recording
                    else None
                ),
                "timing": (
                    (timing, checker.file(timing, f"{where}.timing", MAX_TIMING_BYTES))
                    if timing and recording
                    else None
                ),
            }
        )
    if not monologues:
        checker.add("monologues", "a study needs at least one monologue")
    _check_unique(checker, [m["slug"] for m in monologues], "monologues", "monologue slug")
    _check_unique(checker, [m["order"] for m in monologues], "monologues", "monologue order")

    distractors = []
    for index, entry in enumerate(_entries(manifest, "distractors")):
        where = f"distractors[{index}]"
        distractors.append(
            {
                "label": checker.text(entry, "label", where, DistractorScene),
                "order": checker.integer(entry, "order", where, DistractorScene),
                "image": (entry.get("image"), checker.image(entry.get("image"), where)),
            }
        )
    _check_unique(checker, [d["order"] for d in distractors], "distractors", "distractor order")

    lexicon = _lexicon_read(checker, manifest)

    if checker.problems:
        raise BundleError(checker.problems)
    return {
        "lexicon": lexicon,
        "study": study,
        "scene": (scene_data["image"], *scene),
        "objects": objects,
        "monologues": monologues,
        "distractors": distractors,
    }


def _lexicon_read(checker: _Checker, manifest: dict) -> list[dict[str, str]]:
    raw = manifest.get("lexicon", [])
    if not isinstance(raw, list):
        return []
    entries = []
    for index, entry in enumerate(raw):
        where = f"lexicon[{index}]"
        if not isinstance(entry, dict):
            continue
        try:
            word = lexicon_word_checked(str(entry.get("word", "")))
            phones = pronunciation_clean(str(entry.get("pronunciation", "")))
        except (LexiconRefused, PronunciationError) as error:
            checker.add(where, str(error))
            continue
        if checker.fits(LexiconEntry, "pronunciation", phones, where):
            entries.append({"word": word, "pronunciation": phones})
    _check_unique(checker, [e["word"] for e in entries], "lexicon", "word")
    return entries


def _recording_import(monologue: Monologue, entry: dict, saved: list) -> None:
    """Store a monologue's recording from a bundle, with its timing if the bundle has it."""
    if not entry["recording"]:
        return
    name, data = entry["recording"]
    upload = ContentFile(data, name=PurePosixPath(name).name)
    recording = alignment.recording_set(
        monologue=monologue, upload=upload, align=entry["timing"] is None, log=False
    )
    saved.append(recording.file)
    if entry["timing"] is not None:
        timing_name, timing_data = entry["timing"]
        try:
            alignment.timing_import(
                monologue=monologue, data=timing_data, name=timing_name, log=False
            )
        except TimingRefused as error:
            raise BundleError([f"{MANIFEST}: {monologue.slug}.timing: {error}"]) from None


@transaction.atomic
def study_import(
    *,
    directory: Path,
    slug: str | None = None,
    status: str = Study.DRAFT,
    owner: AbstractBaseUser | None = None,
) -> Study:
    """Import the bundle in directory as a new study owned by owner; all or nothing."""
    material = bundle_read(directory=directory, slug=slug)
    saved: list = []
    try:
        study = Study.objects.create(**material["study"], status=status)
        study_owner_give(study=study, owner=owner)
        name, data, width, height = material["scene"]
        scene = Scene(study=study, width=width, height=height)
        scene.image.save(PurePosixPath(name).name, ContentFile(data), save=False)
        saved.append(scene.image)
        scene.save()
        SceneObject.objects.bulk_create(
            SceneObject(study=study, **entry) for entry in material["objects"]
        )
        LexiconEntry.objects.bulk_create(
            LexiconEntry(study=study, **entry) for entry in material["lexicon"]
        )
        recorded = []
        for entry in material["monologues"]:
            monologue = Monologue.objects.create(
                study=study,
                **{
                    k: v for k, v in entry.items() if k not in ("utterances", "recording", "timing")
                },
            )
            recorded.append((monologue, entry))
            for u_entry in entry["utterances"]:
                utterance = Utterance(
                    monologue=monologue, order=u_entry["order"], text=u_entry["text"]
                )
                if u_entry["audio"]:
                    audio_name, audio_data = u_entry["audio"]
                    utterance.audio.save(
                        PurePosixPath(audio_name).name, ContentFile(audio_data), save=False
                    )
                    saved.append(utterance.audio)
                utterance.save()
                ProbePoint.objects.bulk_create(
                    ProbePoint(utterance=utterance, offset=offset)
                    for offset in u_entry["probe_points"]
                )
        # Aligned once every utterance is written (the task reads the whole transcript).
        for monologue, entry in recorded:
            _recording_import(monologue, entry, saved)
        for entry in material["distractors"]:
            distractor = DistractorScene(study=study, label=entry["label"], order=entry["order"])
            image_name, (image_data, _, _) = entry["image"]
            distractor.image.save(
                PurePosixPath(image_name).name, ContentFile(image_data), save=False
            )
            saved.append(distractor.image)
            distractor.save()
    except BaseException:
        # The rows roll back with the transaction; the files must be removed by hand.
        for field_file in saved:
            field_file.storage.delete(field_file.name)
        raise
    return study
