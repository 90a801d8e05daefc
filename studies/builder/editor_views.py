"""The researcher's pages for a study's scene and its objects with their hotspots."""

from django.contrib import messages
from django.core.exceptions import ValidationError
from django.core.files.storage import default_storage
from django.http import HttpRequest, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.template.loader import render_to_string
from django.urls import reverse
from django.views.decorators.http import require_POST

from studies import objects as object_services
from studies import scenes
from studies.access import study_required
from studies.images import MAX_IMAGE_BYTES
from studies.models import Scene, SceneObject, Study
from studies.palette import colour_next
from studies.presenters import scene_drawing
from studies.protection import MaterialProtected

_PENDING = "studies.scene_pending"


def _problems(error: ValidationError | MaterialProtected) -> list[str]:
    if isinstance(error, MaterialProtected):
        return error.problems
    if hasattr(error, "error_dict"):
        return [
            f"{field}: {message}" for field, msgs in error.message_dict.items() for message in msgs
        ]
    return error.messages


def _pending_drop(request: HttpRequest, study: Study) -> None:
    request.session.pop(_PENDING, None)
    scenes.scene_pending_drop(study=study)


@study_required
def study_scene(request: HttpRequest, slug: str) -> HttpResponse:
    """Upload the scene image, or replace it after a confirmation step."""
    study = get_object_or_404(Study, slug=slug)
    scene = Scene.objects.filter(study=study).first()
    context = {"study": study, "scene": scene, "max_mb": MAX_IMAGE_BYTES // 2**20}
    if request.method != "POST":
        return render(request, "studies/scene.html", context)
    action = request.POST.get("action", "upload")
    if action == "cancel":
        _pending_drop(request, study)
        messages.info(request, "The scene was not replaced.")
        return redirect("study-scene", slug)
    if action == "confirm":
        return _scene_confirm(request, study, context)
    upload = request.FILES.get("image")
    if upload is None:
        context["problems"] = ["image: choose an SVG, PNG or JPEG file to upload."]
        return render(request, "studies/scene.html", context, status=400)
    if upload.size > MAX_IMAGE_BYTES:
        context["problems"] = [
            f"image: {upload.name}: the file is larger than {MAX_IMAGE_BYTES // 2**20} MB"
        ]
        return render(request, "studies/scene.html", context, status=400)
    try:
        checked = scenes.scene_upload_check(name=upload.name, data=upload.read())
    except ValidationError as error:
        context["problems"] = _problems(error)
        return render(request, "studies/scene.html", context, status=400)
    replacement = scenes.scene_replacement(study=study, upload=checked)
    if replacement is None:
        scenes.scene_set(study=study, user=request.user, upload=checked)
        messages.success(request, f"Scene saved: {checked.width} x {checked.height} px.")
        return redirect("study-scene", slug)
    # The upload waits, unserved, until the researcher confirms or cancels.
    name = scenes.scene_pending_store(study=study, upload=checked)
    request.session[_PENDING] = {"study": slug, "name": name, "original": checked.name}
    context.update(replacement=replacement, pending=checked)
    return render(request, "studies/scene.html", context)


def _scene_confirm(request: HttpRequest, study: Study, context: dict) -> HttpResponse:
    pending = request.session.get(_PENDING)
    if (
        not pending
        or pending.get("study") != study.slug
        or not default_storage.exists(pending["name"])
    ):
        context["problems"] = ["There is no upload waiting for confirmation; upload it again."]
        return render(request, "studies/scene.html", context, status=400)
    with default_storage.open(pending["name"], "rb") as handle:
        data = handle.read()
    checked = scenes.scene_upload_check(name=pending["original"], data=data)
    if request.POST.get("confirm") != "yes":
        context.update(
            replacement=scenes.scene_replacement(study=study, upload=checked),
            pending=checked,
            problems=["confirm: tick the box to replace the scene and keep the hotspots."],
        )
        return render(request, "studies/scene.html", context, status=400)
    scenes.scene_set(study=study, user=request.user, upload=checked, confirmed=True)
    _pending_drop(request, study)
    messages.success(
        request, f"Scene replaced: {checked.width} x {checked.height} px; hotspots kept."
    )
    return redirect("study-scene", study.slug)


@study_required
def study_objects(request: HttpRequest, slug: str) -> HttpResponse:
    """Show the scene with every hotspot and edit the objects beside it."""
    study = get_object_or_404(Study.objects.select_related("scene"), slug=slug)
    context = {"study": study}
    status = 200
    if request.method == "POST":
        try:
            done = _object_action(request, study)
        except (ValidationError, MaterialProtected) as error:
            context["problems"] = _problems(error)
            status = 400
        else:
            messages.success(request, done)
            return redirect("study-objects", slug)
    scene = Scene.objects.filter(study=study).first()
    objects = list(study.scene_objects.order_by("order"))
    context.update(
        scene=scene,
        objects=objects,
        scene_objects=scene_drawing(scene=scene, objects=objects) if scene else [],
        aliases_max_length=SceneObject._meta.get_field("aliases").max_length,
        new_colour=colour_next(used=[obj.colour for obj in objects]),
        editor={
            "objects": [_editor_object(study, obj) for obj in objects],
            "width": scene.width if scene else 0,
            "height": scene.height if scene else 0,
            "warnings": object_services.study_hotspot_warnings(study=study),
        },
    )
    return render(request, "studies/objects.html", context, status=status)


def _editor_object(study: Study, obj: SceneObject) -> dict:
    """Return what the hotspot editor holds of an object: its shape and where to save it."""
    return {
        "id": obj.pk,
        "slug": obj.slug,
        "label": obj.label,
        "colour": obj.colour,
        "polygon": obj.polygon,
        "url": reverse("study-object-polygon", args=[study.slug, obj.pk]),
    }


def _object_create(request: HttpRequest, study: Study) -> tuple[SceneObject, str]:
    """Add the object the add form describes; return it and the message saying so."""
    post = request.POST
    created = object_services.object_create(
        study=study,
        user=request.user,
        slug=post.get("slug", "").strip(),
        label=post.get("label", "").strip(),
        colour=post.get("colour", "").strip(),
        aliases=post.get("aliases", ""),
    )
    return created, f"Object {created.slug} added: select it and draw its hotspot."


@study_required
@require_POST
def study_object_add(request: HttpRequest, slug: str) -> JsonResponse:
    """Add an object for the objects page's script; answer its list row and editor data."""
    study = get_object_or_404(Study, slug=slug)
    try:
        created, message = _object_create(request, study)
    except ValidationError as error:
        problems = _problems(error)
        return JsonResponse(
            {"ok": False, "error": " ".join(problems), "problems": problems}, status=400
        )
    objects = list(study.scene_objects.order_by("order").only("pk", "colour"))
    scene = Scene.objects.filter(study=study).first()
    row = render_to_string(
        "studies/_object_row.html",
        {
            "obj": created,
            "scene": scene,
            "first": objects[0].pk == created.pk,
            "last": True,
            "aliases_max_length": SceneObject._meta.get_field("aliases").max_length,
        },
        request=request,
    )
    return JsonResponse(
        {
            "ok": True,
            "message": message,
            "object": _editor_object(study, created),
            "row": row,
            "colour": colour_next(used=[obj.colour for obj in objects]),
        },
        status=201,
    )


def _object_action(request: HttpRequest, study: Study) -> str:
    """Run the object service a form of the objects page asks for; return what was done."""
    post = request.POST
    action = post.get("action", "")
    if action == "create":
        return _object_create(request, study)[1]
    try:
        scene_object = study.scene_objects.get(pk=int(post.get("object", "")))
    except (ValueError, OverflowError, SceneObject.DoesNotExist):
        raise ValidationError("object: no such object in this study.") from None
    if action == "update":
        object_services.object_update(
            scene_object=scene_object,
            user=request.user,
            slug=post.get("slug", "").strip(),
            label=post.get("label", "").strip(),
            colour=post.get("colour", "").strip(),
            aliases=post.get("aliases"),
        )
        return f"Object {scene_object.slug} saved."
    if action == "delete":
        object_services.object_delete(scene_object=scene_object, user=request.user)
        return f"Object {scene_object.slug} deleted."
    if action in ("up", "down"):
        object_services.object_move(
            scene_object=scene_object, user=request.user, step=-1 if action == "up" else 1
        )
        return f"Object {scene_object.slug} moved {action}."
    raise ValidationError("action: unknown action.")
