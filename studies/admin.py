"""Admin for the study material, with the scene drawn and its hotspots overlaid."""

from django import forms
from django.contrib import admin
from django.template.loader import render_to_string
from django.utils.safestring import SafeString

from studies.access import StudyScopedAdmin
from studies.audio import AUDIO_TYPES, MAX_AUDIO_BYTES, AudioError, audio_duration
from studies.images import IMAGE_TYPES, MAX_IMAGE_BYTES, ImageError, image_check
from studies.models import DistractorScene, Monologue, Scene, SceneObject, Study, Utterance
from studies.presenters import scene_drawing
from studies.protection import MaterialProtected, material_check
from studies.study_services import study_delete


def hotspot_preview(study: Study) -> SafeString | str:
    """Draw the study's scene with every hotspot polygon and its label on top."""
    scene = getattr(study, "scene", None)
    if scene is None or not scene.image:
        return "No scene yet: add one below and save."
    objects = study.scene_objects.order_by("order")
    return render_to_string(
        "studies/_scene.html",
        {
            "scene": scene,
            "objects": scene_drawing(scene=scene, objects=objects),
            "mode": "outline",
            "numbered": True,
            "scene_class": "hotspot-preview",
            "scene_alt": "Scene with hotspots",
        },
    )


IMAGE_HELP = (
    f"{', '.join(sorted(IMAGE_TYPES))}; checked by content. An SVG may not hold script, event "
    "handlers, foreignObject or references to other files."
)
AUDIO_HELP = f"{', '.join(sorted(AUDIO_TYPES))}; its duration must be readable."


def _uploaded(field_file, limit: int) -> bytes | None:
    """Return at most limit + 1 bytes of a new upload, or None when the file is not new."""
    if not field_file or not hasattr(field_file, "content_type"):
        return None
    field_file.seek(0)
    data = field_file.read(limit + 1)
    field_file.seek(0)
    return data


def _checked_image(field_file) -> tuple[int, int] | None:
    """Return the size of a newly uploaded image, or raise ValidationError saying why it is refused."""
    data = _uploaded(field_file, MAX_IMAGE_BYTES)
    if data is None:
        return None
    try:
        return image_check(data, field_file.name)
    except ImageError as error:
        raise forms.ValidationError(str(error)) from None


class SceneForm(forms.ModelForm):
    """Take the scene's intrinsic size from the uploaded image instead of asking for it."""

    class Meta:
        model = Scene
        fields = ("study", "image")
        help_texts = {"image": IMAGE_HELP}

    def clean_image(self):
        image = self.cleaned_data["image"]
        size = _checked_image(image)
        if size is not None:
            self.instance.width, self.instance.height = size
        return image


class DistractorForm(forms.ModelForm):
    """Accept a distractor scene only if it is an image a study may show."""

    class Meta:
        model = DistractorScene
        fields = ("study", "label", "image", "order")
        help_texts = {"image": IMAGE_HELP}

    def clean_image(self):
        image = self.cleaned_data["image"]
        _checked_image(image)
        return image


class UtteranceForm(forms.ModelForm):
    """Accept an utterance's audio only if its duration can be read."""

    class Meta:
        model = Utterance
        fields = ("monologue", "order", "text", "audio")
        help_texts = {"audio": AUDIO_HELP}

    def clean_audio(self):
        audio = self.cleaned_data["audio"]
        data = _uploaded(audio, MAX_AUDIO_BYTES)
        if data is not None:
            try:
                audio_duration(data, audio.name)
            except AudioError as error:
                raise forms.ValidationError(str(error)) from None
        return audio


def _guarded_changes(form: forms.ModelForm, deleted: bool) -> list[tuple[Study, str, object]]:
    """Return the (study, change, target) of material_check that saving form would make."""
    instance = form.instance
    if isinstance(instance, SceneObject):
        if deleted:
            return [(instance.study, "object_delete", instance)]
        return [(instance.study, "object_reslug", instance)] if "slug" in form.changed_data else []
    if isinstance(instance, Utterance):
        study = instance.monologue.study
        if deleted:
            return [
                (study, "utterance_delete", instance),
                (study, "monologue_length", instance.monologue),
            ]
        fields = {"text": "utterance_text", "audio": "utterance_audio"}
        return [
            (study, change, instance)
            for field, change in fields.items()
            if field in form.changed_data
        ]
    if isinstance(instance, Monologue) and deleted:
        return [(instance.study, "monologue_delete", instance)]
    return []


def _refusals(changes: list[tuple[Study, str, object]]) -> list[str]:
    problems = []
    for study, change, target in changes:
        try:
            material_check(study=study, change=change, target=target)
        except MaterialProtected as refused:
            problems += [p for p in refused.problems if p not in problems]
    return problems


class GuardedFormSet(forms.BaseInlineFormSet):
    """An inline formset that refuses, as the builder does, edits that would corrupt data."""

    def clean(self):
        super().clean()
        changes = []
        for form in self.forms:
            if not hasattr(form, "cleaned_data"):
                continue
            deleted = self.can_delete and self._should_delete_form(form)
            if form.instance.pk:
                changes += _guarded_changes(form, deleted)
            elif form.has_changed() and not deleted and isinstance(form.instance, Utterance):
                changes.append((self.instance.study, "monologue_length", self.instance))
        problems = _refusals(changes)
        if problems:
            raise forms.ValidationError(problems)


class GuardedObjectForm(forms.ModelForm):
    """A scene object's form that refuses a new slug once data names the object by it."""

    class Meta:
        model = SceneObject
        fields = ("study", "slug", "label", "colour", "order", "polygon")

    def clean(self):
        cleaned = super().clean()
        if self.instance.pk:
            problems = _refusals(_guarded_changes(self, deleted=False))
            if problems:
                raise forms.ValidationError(problems)
        return cleaned


class SceneInline(admin.StackedInline):
    model = Scene
    form = SceneForm
    extra = 0


class SceneObjectInline(admin.TabularInline):
    model = SceneObject
    formset = GuardedFormSet
    extra = 0
    fields = ("order", "slug", "label", "colour", "polygon")


class MonologueInline(admin.TabularInline):
    model = Monologue
    formset = GuardedFormSet
    extra = 0
    fields = ("order", "slug", "title")
    show_change_link = True


class DistractorInline(admin.TabularInline):
    model = DistractorScene
    form = DistractorForm
    extra = 0


@admin.register(Study)
class StudyAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = ""
    list_display = ("slug", "title", "status", "created_at")
    search_fields = ("slug", "title")
    # Launching and closing go through the study's page, which checks readiness first.
    readonly_fields = ("status", "scene_with_hotspots")
    fieldsets = (
        (None, {"fields": ("slug", "title", "status", "description")}),
        ("Texts", {"fields": ("consent_text", "guidelines")}),
        ("Scene", {"fields": ("scene_with_hotspots",)}),
    )
    inlines = (SceneInline, SceneObjectInline, MonologueInline, DistractorInline)

    class Media:
        css = {"all": ("studies/admin.css",)}

    def delete_model(self, request, obj: Study) -> None:
        study_delete(study=obj)

    def delete_queryset(self, request, queryset) -> None:
        # One by one, so that each study's stored files go with it.
        for study in queryset:
            study_delete(study=study)

    @admin.display(description="Scene and hotspots")
    def scene_with_hotspots(self, study: Study):
        return hotspot_preview(study) if study.pk else "Save the study first."


@admin.register(Scene)
class SceneAdmin(StudyScopedAdmin, admin.ModelAdmin):
    form = SceneForm
    list_display = ("study", "width", "height")
    readonly_fields = ("hotspots",)

    class Media:
        css = {"all": ("studies/admin.css",)}

    @admin.display(description="Hotspots")
    def hotspots(self, scene: Scene):
        return hotspot_preview(scene.study) if scene.pk else "-"


@admin.register(SceneObject)
class SceneObjectAdmin(StudyScopedAdmin, admin.ModelAdmin):
    form = GuardedObjectForm
    list_display = ("label", "slug", "study", "order", "colour")
    list_filter = ("study",)


class UtteranceInline(admin.TabularInline):
    model = Utterance
    form = UtteranceForm
    formset = GuardedFormSet
    extra = 0
    fields = ("order", "text", "audio")


@admin.register(Monologue)
class MonologueAdmin(StudyScopedAdmin, admin.ModelAdmin):
    list_display = ("title", "slug", "study", "order")
    list_filter = ("study",)
    inlines = (UtteranceInline,)


@admin.register(DistractorScene)
class DistractorSceneAdmin(StudyScopedAdmin, admin.ModelAdmin):
    form = DistractorForm
    list_display = ("label", "study", "order")
    list_filter = ("study",)
