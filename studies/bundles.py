"""Study bundles: a folder with study.json and the media files, exported and imported whole."""

import json
import shutil
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from django.core.files.base import ContentFile
from django.db import transaction

from studies.images import ImageError, image_size
from studies.models import DistractorScene, Monologue, Scene, SceneObject, Study, Utterance
from studies.validators import COLOUR_RE, SLUG_RE, polygon_problems

SCHEMA = "givenness.study/1"
MANIFEST = "study.json"
AUDIO_SUFFIXES = {".ogg", ".oga", ".mp3", ".wav", ".m4a", ".opus", ".webm"}
IMAGE_SUFFIXES = {".svg", ".png"}


class BundleError(Exception):
    """A bundle that cannot be imported; problems holds one line per fault."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


def study_to_dict(study: Study) -> dict[str, Any]:
    """Return the study's material as the JSON-safe manifest of a bundle."""
    objects = list(study.scene_objects.order_by("order"))
    monologues = list(study.monologues.order_by("order").prefetch_related("utterances"))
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
            {"slug": o.slug, "label": o.label, "colour": o.colour, "order": o.order}
            for o in objects
        ],
        "hotspots": {o.slug: [list(point) for point in o.polygon] for o in objects},
        "monologues": [
            {
                "slug": m.slug,
                "title": m.title,
                "description": m.description,
                "order": m.order,
                "utterances": [
                    {
                        "order": u.order,
                        "text": u.text,
                        "audio": (
                            _media_name(f"audio/{m.slug}-{u.order}", u.audio.name)
                            if u.audio
                            else None
                        ),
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
    }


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


@dataclass
class _Checker:
    """Collect the problems of one manifest, each prefixed with where it was found."""

    directory: Path
    problems: list[str]

    def add(self, where: str, message: str) -> None:
        self.problems.append(f"{MANIFEST}: {where}: {message}")

    def text(self, data: dict, key: str, where: str, *, required: bool = True) -> str:
        value = data.get(key, "" if not required else None)
        if value is None:
            self.add(where, f"'{key}' is missing")
            return ""
        if not isinstance(value, str):
            self.add(where, f"'{key}' must be a string, not {type(value).__name__}")
            return ""
        if required and not value.strip():
            self.add(where, f"'{key}' must not be empty")
        return value

    def integer(self, data: dict, key: str, where: str) -> int | None:
        value = data.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            self.add(where, f"'{key}' must be a positive integer, not {value!r}")
            return None
        return value

    def slug(self, data: dict, where: str) -> str:
        value = self.text(data, "slug", where)
        if value and not SLUG_RE.match(value):
            self.add(where, f"slug {value!r} may hold only a-z, 0-9, '-' and '_'")
        return value

    def file(self, relative: object, where: str, suffixes: set[str]) -> bytes | None:
        if not isinstance(relative, str) or not relative:
            self.add(where, f"a file path is required, not {relative!r}")
            return None
        pure = PurePosixPath(relative)
        if pure.is_absolute() or ".." in pure.parts:
            self.add(where, f"{relative!r} must be a path inside the bundle")
            return None
        if pure.suffix.lower() not in suffixes:
            self.add(where, f"{relative!r} must be one of {', '.join(sorted(suffixes))}")
            return None
        path = self.directory / relative
        if not path.is_file():
            self.add(where, f"file {relative!r} is missing from the bundle")
            return None
        return path.read_bytes()

    def image(self, relative: object, where: str) -> tuple[bytes, int, int] | None:
        data = self.file(relative, where, IMAGE_SUFFIXES)
        if data is None:
            return None
        try:
            width, height = image_size(data, str(relative))
        except ImageError as error:
            self.add(where, str(error))
            return None
        return data, width, height


def _check_list(checker: _Checker, manifest: dict, key: str) -> list[dict]:
    value = manifest.get(key, [])
    if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
        checker.add(key, "must be a list of objects")
        return []
    return value


def _check_unique(checker: _Checker, values: list, where: str, what: str) -> None:
    seen = set()
    for value in values:
        if value in seen and value not in ("", None):
            checker.add(where, f"duplicate {what} {value!r}")
        seen.add(value)


def bundle_read(*, directory: Path, slug: str | None = None) -> dict[str, Any]:
    """Validate the bundle in directory and return its material, or raise BundleError."""
    directory = Path(directory)
    path = directory / MANIFEST
    if not path.is_file():
        raise BundleError([f"{directory}: no {MANIFEST} in this folder"])
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise BundleError([f"{MANIFEST}: not UTF-8 text"]) from None
    except json.JSONDecodeError as error:
        raise BundleError(
            [f"{MANIFEST}: line {error.lineno}, column {error.colno}: bad JSON: {error.msg}"]
        ) from None
    if not isinstance(manifest, dict):
        raise BundleError([f"{MANIFEST}: the top level must be an object"])
    if manifest.get("schema") != SCHEMA:
        raise BundleError(
            [f"{MANIFEST}: schema: expected {SCHEMA!r}, found {manifest.get('schema')!r}"]
        )

    checker = _Checker(directory, [])
    study_data = manifest.get("study")
    if not isinstance(study_data, dict):
        checker.add("study", "must be an object")
        study_data = {}
    study = {
        "slug": slug or checker.slug(study_data, "study"),
        "title": checker.text(study_data, "title", "study"),
        "description": checker.text(study_data, "description", "study", required=False),
        "consent_text": checker.text(study_data, "consent_text", "study", required=False),
        "guidelines": checker.text(study_data, "guidelines", "study", required=False),
    }
    if slug and not SLUG_RE.match(slug):
        checker.add("study", f"slug {slug!r} may hold only a-z, 0-9, '-' and '_'")
    if study["slug"] and Study.objects.filter(slug=study["slug"]).exists():
        checker.add("study.slug", f"a study with slug {study['slug']!r} already exists")

    scene = None
    scene_data = manifest.get("scene")
    if not isinstance(scene_data, dict):
        checker.add("scene", "must be an object with an 'image'")
    else:
        scene = checker.image(scene_data.get("image"), "scene.image")

    objects = []
    for index, entry in enumerate(_check_list(checker, manifest, "objects")):
        where = f"objects[{index}]"
        colour = checker.text(entry, "colour", where)
        if colour and not COLOUR_RE.match(colour):
            checker.add(where, f"colour {colour!r} is not of the form #rrggbb")
        objects.append(
            {
                "slug": checker.slug(entry, where),
                "label": checker.text(entry, "label", where),
                "colour": colour,
                "order": checker.integer(entry, "order", where),
            }
        )
    if not objects:
        checker.add("objects", "a study needs at least one scene object")
    _check_unique(checker, [o["slug"] for o in objects], "objects", "object slug")
    _check_unique(checker, [o["order"] for o in objects], "objects", "object order")

    hotspots = manifest.get("hotspots", {})
    if not isinstance(hotspots, dict):
        checker.add("hotspots", "must be an object mapping object slugs to polygons")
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
    for index, entry in enumerate(_check_list(checker, manifest, "monologues")):
        where = f"monologues[{index}]"
        utterances = []
        raw_utterances = entry.get("utterances")
        if not isinstance(raw_utterances, list) or not raw_utterances:
            checker.add(where, "'utterances' must be a non-empty list")
            raw_utterances = []
        for u_index, u_entry in enumerate(raw_utterances):
            u_where = f"{where}.utterances[{u_index}]"
            if not isinstance(u_entry, dict):
                checker.add(u_where, "must be an object")
                continue
            audio = u_entry.get("audio")
            utterances.append(
                {
                    "order": checker.integer(u_entry, "order", u_where),
                    "text": checker.text(u_entry, "text", u_where),
                    "audio": (
                        (audio, checker.file(audio, f"{u_where}.audio", AUDIO_SUFFIXES))
                        if audio
                        else None
                    ),
                }
            )
        orders = sorted(u["order"] for u in utterances if u["order"] is not None)
        if orders and orders != list(range(1, len(utterances) + 1)):
            checker.add(where, f"utterance orders must be 1..{len(utterances)}, found {orders}")
        monologues.append(
            {
                "slug": checker.slug(entry, where),
                "title": checker.text(entry, "title", where),
                "description": checker.text(entry, "description", where, required=False),
                "order": checker.integer(entry, "order", where),
                "utterances": utterances,
            }
        )
    if not monologues:
        checker.add("monologues", "a study needs at least one monologue")
    _check_unique(checker, [m["slug"] for m in monologues], "monologues", "monologue slug")
    _check_unique(checker, [m["order"] for m in monologues], "monologues", "monologue order")

    distractors = []
    for index, entry in enumerate(_check_list(checker, manifest, "distractors")):
        where = f"distractors[{index}]"
        distractors.append(
            {
                "label": checker.text(entry, "label", where),
                "order": checker.integer(entry, "order", where),
                "image": (entry.get("image"), checker.image(entry.get("image"), where)),
            }
        )
    _check_unique(checker, [d["order"] for d in distractors], "distractors", "distractor order")

    if checker.problems:
        raise BundleError(checker.problems)
    return {
        "study": study,
        "scene": (scene_data["image"], *scene),
        "objects": objects,
        "monologues": monologues,
        "distractors": distractors,
    }


@transaction.atomic
def study_import(*, directory: Path, slug: str | None = None) -> Study:
    """Import the bundle in directory as a new study; write nothing if anything is wrong."""
    material = bundle_read(directory=directory, slug=slug)
    saved: list = []
    try:
        study = Study.objects.create(**material["study"])
        name, data, width, height = material["scene"]
        scene = Scene(study=study, width=width, height=height)
        scene.image.save(PurePosixPath(name).name, ContentFile(data), save=False)
        saved.append(scene.image)
        scene.save()
        SceneObject.objects.bulk_create(
            SceneObject(study=study, **entry) for entry in material["objects"]
        )
        for entry in material["monologues"]:
            monologue = Monologue.objects.create(
                study=study, **{k: v for k, v in entry.items() if k != "utterances"}
            )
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
