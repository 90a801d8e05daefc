"""Write the scene objects of a study: create, edit, hotspot shape, order, delete."""

import json
from collections.abc import Sequence
from datetime import timedelta

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import DatabaseError, connection, transaction
from django.db.models import Max
from django.utils import timezone

from studies.geometry import hotspot_warnings
from studies.models import SceneObject, Study, StudyChange
from studies.palette import colour_next
from studies.protection import material_change_merge, material_change_record, material_check
from studies.validators import SLUG_RE, alias_problems, aliases_normalised, field_problems

# Saves of one object's shape by one user closer together than this are logged as one change.
POLYGON_EDIT_MERGE = timedelta(seconds=30)

# Orders are unique per study, so a reordering first moves every row out of the way.
_ORDER_OFFSET = 1_000_000


def _checked(values: dict[str, object]) -> None:
    """Raise ValidationError naming every field of SceneObject whose value cannot be stored."""
    problems = {}
    for name, value in values.items():
        found = field_problems(SceneObject, name, value)
        if name == "slug" and value and not SLUG_RE.match(str(value)):
            found = ["use lower-case letters, digits and single - or _ between them"]
        if name == "aliases" and not found:
            found = alias_problems(str(value))
        if found:
            problems[name] = found
    if problems:
        raise ValidationError(problems)


def _slug_free(*, study: Study, slug: str, exclude: int | None = None) -> None:
    taken = SceneObject.objects.filter(study=study, slug=slug).exclude(pk=exclude)
    if taken.exists():
        raise ValidationError({"slug": [f"the study already has an object {slug!r}"]})


@transaction.atomic
def object_create(
    *,
    study: Study,
    user: AbstractBaseUser,
    slug: str,
    label: str,
    colour: str = "",
    aliases: str = "",
    polygon: list | None = None,
) -> SceneObject:
    """Add an object at the end of the study's order; without a polygon it has no hotspot yet.

    Without a colour it gets the first colour of the palette that no object of the study has.
    """
    if not colour:
        colour = colour_next(used=study.scene_objects.values_list("colour", flat=True))
    aliases = aliases_normalised(aliases) if not alias_problems(aliases) else aliases
    values = {"slug": slug, "label": label, "colour": colour, "aliases": aliases}
    if polygon:
        values["polygon"] = polygon
    _checked(values)
    _slug_free(study=study, slug=slug)
    last = SceneObject.objects.filter(study=study).aggregate(last=Max("order"))["last"]
    scene_object = SceneObject.objects.create(
        study=study,
        slug=slug,
        label=label,
        colour=colour,
        aliases=aliases,
        polygon=polygon or [],
        order=(last or 0) + 1,
    )
    material_change_record(study=study, user=user, what=f"object {slug} added")
    return scene_object


@transaction.atomic
def object_update(
    *,
    scene_object: SceneObject,
    user: AbstractBaseUser,
    slug: str,
    label: str,
    colour: str,
    aliases: str | None = None,
) -> SceneObject:
    """Change an object's slug, label, colour and aliases; a new slug must not orphan data."""
    if aliases is None:
        aliases = scene_object.aliases
    # Trimmed before the length check, so "a ,b" and "a, b" are one value.
    aliases = aliases_normalised(aliases) if not alias_problems(aliases) else aliases
    _checked({"slug": slug, "label": label, "colour": colour, "aliases": aliases})
    study = scene_object.study
    changed = []
    if slug != scene_object.slug:
        _slug_free(study=study, slug=slug, exclude=scene_object.pk)
        material_check(study=study, change="object_reslug", target=scene_object)
        changed.append(f"slug {scene_object.slug} -> {slug}")
    if label != scene_object.label:
        changed.append(f"label {label!r}")
    if colour != scene_object.colour:
        changed.append(f"colour {colour}")
    if aliases != scene_object.aliases:
        changed.append(f"aliases {aliases!r}")
    if not changed:
        return scene_object
    scene_object.slug, scene_object.label, scene_object.colour = slug, label, colour
    scene_object.aliases = aliases
    scene_object.save(update_fields=["slug", "label", "colour", "aliases"])
    material_change_record(study=study, user=user, what=f"object {slug}: {', '.join(changed)}")
    return scene_object


def object_polygon_set(
    *, scene_object: SceneObject, user: AbstractBaseUser, polygon: list
) -> SceneObject:
    """Store a new hotspot shape (normalised 0..1) of an object; an empty list removes it."""
    if polygon != []:
        _checked({"polygon": polygon})
    scene_object.polygon = [[float(x), float(y)] for x, y in polygon]
    what = "hotspot shape" if polygon else "hotspot removed"
    what = f"object {scene_object.slug}: {what}"[:500]
    if connection.vendor == "postgresql" and user is not None and user.is_authenticated:
        _polygon_store_in_one_statement(scene_object=scene_object, user=user, what=what)
        return scene_object
    with transaction.atomic():
        scene_object.save(update_fields=["polygon"])
        # The editor saves after every drag: a run of them is one edit in the log, not dozens.
        material_change_merge(
            study_id=scene_object.study_id, user=user, what=what, within=POLYGON_EDIT_MERGE
        )
    return scene_object


def _polygon_store_in_one_statement(
    *, scene_object: SceneObject, user: AbstractBaseUser, what: str
) -> None:
    """Store the shape and merge or add its change-log row in one PostgreSQL statement.

    The editor saves after every drag, so each round trip counts: one statement is atomic by
    itself and needs neither BEGIN nor COMMIT. It does what the other branch of
    object_polygon_set does with the ORM (studies.protection.material_change_merge): the log
    row is added only if no row of the same edit by the same user is younger than
    POLYGON_EDIT_MERGE, which is moved to now instead. Written out because
    benchmarks/builder_save.py needs it: its p95 was 41-65 ms against the 50 ms budget with
    the ORM's statements in a transaction, 24-40 ms with this one.
    """
    quote = connection.ops.quote_name

    def column(model, name: str) -> str:
        return quote(model._meta.get_field(name).column)

    objects, changes = quote(SceneObject._meta.db_table), quote(StudyChange._meta.db_table)
    object_id, polygon = column(SceneObject, "id"), column(SceneObject, "polygon")
    change_id, study, change_user, change_what, at = (
        column(StudyChange, name) for name in ("id", "study", "user", "what", "at")
    )
    sql = f"""
        WITH moved AS (
            UPDATE {objects} SET {polygon} = %(polygon)s::jsonb WHERE {object_id} = %(object)s
            RETURNING {object_id}
        ), merged AS (
            UPDATE {changes} SET {at} = %(now)s WHERE {change_id} = (
                SELECT {change_id} FROM {changes}
                WHERE {study} = %(study)s AND {change_user} = %(user)s
                AND {change_what} = %(what)s AND {at} >= %(since)s
                ORDER BY {at} DESC, {change_id} DESC LIMIT 1
            ) AND EXISTS (SELECT 1 FROM moved)
            RETURNING {change_id}
        ), added AS (
            INSERT INTO {changes} ({study}, {change_user}, {change_what}, {at})
            SELECT %(study)s, %(user)s, %(what)s, %(now)s
            WHERE EXISTS (SELECT 1 FROM moved) AND NOT EXISTS (SELECT 1 FROM merged)
            RETURNING {change_id}
        )
        SELECT count(*) FROM moved
    """
    now = timezone.now()
    params = {
        "polygon": json.dumps(scene_object.polygon),
        "object": scene_object.pk,
        "now": now,
        "since": now - POLYGON_EDIT_MERGE,
        "study": scene_object.study_id,
        "user": user.pk,
        "what": what,
    }
    with connection.cursor() as cursor:
        cursor.execute(sql, params)
        (stored,) = cursor.fetchone()
    if not stored:
        raise DatabaseError("The object was deleted while its hotspot was saved.")


@transaction.atomic
def object_delete(*, scene_object: SceneObject, user: AbstractBaseUser) -> None:
    """Delete an object unless answers or mentions refer to it; close the gap in the order."""
    study = scene_object.study
    material_check(study=study, change="object_delete", target=scene_object)
    slug = scene_object.slug
    scene_object.delete()
    _renumber(
        study=study, ids=list(study.scene_objects.order_by("order").values_list("pk", flat=True))
    )
    material_change_record(study=study, user=user, what=f"object {slug} deleted")


@transaction.atomic
def objects_reorder(*, study: Study, user: AbstractBaseUser, ids: Sequence[int]) -> None:
    """Put the study's objects in the order of ids (every object of the study, once)."""
    current = set(study.scene_objects.values_list("pk", flat=True))
    if len(ids) != len(set(ids)) or set(ids) != current:
        raise ValidationError("The new order must name every object of the study once.")
    _renumber(study=study, ids=list(ids))
    material_change_record(study=study, user=user, what="objects reordered")


@transaction.atomic
def object_move(*, scene_object: SceneObject, user: AbstractBaseUser, step: int) -> None:
    """Move an object one place up (step -1) or down (+1) in its study's order."""
    study = scene_object.study
    ids = list(study.scene_objects.order_by("order").values_list("pk", flat=True))
    index = ids.index(scene_object.pk)
    target = index + step
    if step not in (-1, 1) or not 0 <= target < len(ids):
        return
    ids[index], ids[target] = ids[target], ids[index]
    objects_reorder(study=study, user=user, ids=ids)


def _renumber(*, study: Study, ids: list[int]) -> None:
    rows = SceneObject.objects.filter(study=study)
    for position, pk in enumerate(ids, start=1):
        rows.filter(pk=pk).update(order=_ORDER_OFFSET + position)
    for position, pk in enumerate(ids, start=1):
        rows.filter(pk=pk).update(order=position)


def shapes_hotspot_warnings(
    *, shapes: list[tuple[str, list]], width: int | None, height: int | None
) -> list[str]:
    """Return the warnings about (label, polygon) hotspots on a phone; none without a scene."""
    if width is None or height is None:
        return []
    return hotspot_warnings(objects=shapes, width=width, height=height)


def study_hotspot_warnings(*, study: Study) -> list[str]:
    """Return the warnings about the study's hotspots on a phone (size, overlap)."""
    # Every save answers these, so a single query reads the scene's size with the shapes.
    rows = list(
        SceneObject.objects.filter(study=study)
        .order_by("order")
        .values_list("label", "polygon", "study__scene__width", "study__scene__height")
    )
    if not rows or rows[0][2] is None:
        return []
    objects = [(label, polygon) for label, polygon, _, _ in rows]
    return hotspot_warnings(objects=objects, width=rows[0][2], height=rows[0][3])
