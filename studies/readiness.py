"""Check whether a study's material is complete enough to launch."""

from collections.abc import Callable
from dataclasses import dataclass

from django.urls import reverse

from studies.audio import stored_audio_duration
from studies.geometry import hotspot_warnings, polygon_outside
from studies.models import ProbePoint, Study
from studies.prefixes import monologue_recording, step_end_seconds
from studies.steps import inner_word_ends, study_steps

ERROR = "error"
WARNING = "warning"

# Checks that need survey or annotator knowledge are registered by those apps in ready().
_checks: list[Callable[[Study], list["Finding"]]] = []


@dataclass(frozen=True)
class Finding:
    """One line of the readiness list: its level, what is wrong and the URL where it is fixed."""

    level: str  # "error" blocks launching, "warning" does not
    message: str
    url: str = ""


def register_check(check: Callable[[Study], list[Finding]]) -> None:
    """Add check(study) -> findings to every readiness check."""
    if check not in _checks:
        _checks.append(check)


def study_readiness(*, study: Study) -> list[Finding]:
    """Return every finding of every check on study, errors first, then warnings."""
    findings = material_findings(study)
    findings += [finding for check in _checks for finding in check(study)]
    return sorted(findings, key=lambda f: f.level != ERROR)


def readiness_errors(*, study: Study) -> list[Finding]:
    """Return the findings that block launching study."""
    return [finding for finding in study_readiness(study=study) if finding.level == ERROR]


def builder_url(study: Study, part: str) -> str:
    """Return the URL of the builder page where part of study's material is edited."""
    return reverse(f"study-{part}", args=[study.slug])


def material_findings(study: Study) -> list[Finding]:
    """Return the findings about the material itself: scene, hotspots, audio, texts."""
    return [
        *_scene_findings(study),
        *_utterance_findings(study),
        *probe_point_findings(study),
        *recording_findings(study),
        *_distractor_findings(study),
        *_text_findings(study),
    ]


def _scene_findings(study: Study) -> list[Finding]:
    objects_url = builder_url(study, "objects")
    if not hasattr(study, "scene"):
        return [Finding(ERROR, "The study has no scene picture.", builder_url(study, "scene"))]
    scene = study.scene
    objects = list(study.scene_objects.order_by("order"))
    if not objects:
        return [Finding(ERROR, "The scene has no objects to click.", objects_url)]
    findings = []
    for obj in objects:
        polygon = obj.polygon
        if not isinstance(polygon, list) or len(polygon) < 3:
            findings.append(Finding(ERROR, f"Object {obj.label} has no hotspot.", objects_url))
        elif polygon_outside(polygon):
            findings.append(
                Finding(
                    ERROR, f"The hotspot of {obj.label} reaches outside the picture.", objects_url
                )
            )
    pairs = [(obj.label, obj.polygon) for obj in objects]
    findings += [
        Finding(WARNING, message, objects_url)
        for message in hotspot_warnings(objects=pairs, width=scene.width, height=scene.height)
    ]
    return findings


def _utterance_findings(study: Study) -> list[Finding]:
    url = builder_url(study, "monologues")
    monologues = list(
        study.monologues.prefetch_related("utterances")
        .select_related("recording")
        .order_by("order")
    )
    if not monologues:
        return [Finding(ERROR, "The study has no monologue.", url)]
    findings = []
    lengths = {}
    for monologue in monologues:
        utterances = sorted(monologue.utterances.all(), key=lambda u: u.order)
        lengths[monologue.title] = len(utterances)
        if not utterances:
            findings.append(Finding(ERROR, f"Monologue {monologue.title} has no utterance.", url))
        # With a recording of the whole monologue, an utterance needs no file of its own.
        recorded = hasattr(monologue, "recording")
        for utterance in utterances:
            name = f"Utterance {utterance.order} of {monologue.title}"
            if not utterance.audio and recorded:
                continue
            if not utterance.audio:
                findings.append(Finding(ERROR, f"{name} has no audio.", url))
            elif stored_audio_duration(utterance.audio) is None:
                findings.append(
                    Finding(
                        ERROR,
                        f"{name}: the duration of its audio cannot be read, so the survey could "
                        "not tell whether a participant listened to the end.",
                        url,
                    )
                )
    if len(set(lengths.values())) > 1:
        shown = ", ".join(f"{title} {n}" for title, n in lengths.items())
        findings.append(
            Finding(
                WARNING,
                f"The monologues differ in length ({shown} utterances): the paper's design has "
                "equal lengths, though the survey and the models work either way.",
                url,
            )
        )
    return findings


def words_span(first: int, last: int) -> str:
    """Return "Word 5", or "Words 31" and an en dash and "35"."""
    return f"Word {first}" if first == last else f"Words {first}\u2013{last}"


def recording_findings(study: Study) -> list[Finding]:
    """Return what blocks the monologues' recordings: alignment unfinished, failed or fitting
    badly, a transcript changed since, words without a pronunciation."""
    from studies.alignment import monologue_lexicon, monologue_tokens, monologue_unknown_words
    from studies.models import Recording, Word

    url = builder_url(study, "monologues")
    lexicon_url = builder_url(study, "lexicon")
    lexicon = monologue_lexicon(study)
    findings = []
    recordings = Recording.objects.filter(monologue__study=study).select_related("monologue")
    for recording in recordings.order_by("monologue__order"):
        monologue = recording.monologue
        name = f"monologue {monologue.order} ({monologue.title})"
        unknown = monologue_unknown_words(monologue, lexicon)
        if unknown:
            findings.append(
                Finding(
                    ERROR,
                    f"The aligner has no pronunciation for {len(unknown)} word(s) of {name}: "
                    f"{', '.join(unknown)}. Add them to the study's lexicon, then align again.",
                    lexicon_url,
                )
            )
        if recording.is_pending:
            findings.append(
                Finding(ERROR, f"The recording of {name} is {recording.status} for alignment.", url)
            )
            continue
        if recording.status == Recording.Status.FAILED:
            findings.append(
                Finding(
                    ERROR, f"The recording of {name} could not be aligned: {recording.error}", url
                )
            )
            continue
        stored = list(
            Word.objects.filter(utterance__monologue=monologue)
            .order_by("utterance__order", "index")
            .values_list("utterance_id", "char_start", "char_end")
        )
        current = [(u.pk, t.start, t.end) for u, _, t in monologue_tokens(monologue)]
        if stored != current:
            findings.append(
                Finding(
                    ERROR,
                    f"The transcript of {name} changed since its recording was aligned: align "
                    "it again.",
                    url,
                )
            )
            continue
        for problem in recording.problems:
            what = problem["what"]
            findings.append(
                Finding(
                    ERROR,
                    f"{words_span(problem['first'], problem['last'])} of {name}"
                    f"{'' if what.startswith(':') else ' '}{what}.",
                    url,
                )
            )
    return findings


def _distractor_findings(study: Study) -> list[Finding]:
    if study.distractors.exists():
        return []
    return [
        Finding(
            ERROR,
            "The attention check needs at least one distractor scene.",
            builder_url(study, "distractors"),
        )
    ]


def _text_findings(study: Study) -> list[Finding]:
    url = builder_url(study, "edit")
    findings = []
    if not study.consent_text.strip():
        findings.append(Finding(ERROR, "The study has no consent text for participants.", url))
    if not study.guidelines.strip():
        findings.append(
            Finding(WARNING, "The study has no annotation guidelines for annotators.", url)
        )
    return findings


def probe_point_findings(study: Study) -> list[Finding]:
    """Return what is wrong with the study's probe points: inside a word, or nothing to cut."""
    url = builder_url(study, "probe-points")
    findings = []
    rows = ProbePoint.objects.filter(utterance__monologue__study=study).select_related(
        "utterance__monologue"
    )
    for point in rows.order_by("utterance__monologue__order", "utterance__order", "offset"):
        utterance = point.utterance
        if point.offset not in inner_word_ends(utterance.text):
            before = utterance.text[max(0, point.offset - 12) : point.offset]
            after = utterance.text[point.offset : point.offset + 12]
            findings.append(
                Finding(
                    WARNING,
                    f"The probe point of utterance {utterance.order} of "
                    f"{utterance.monologue.title} is not at the end of a word (“…{before}|"
                    f"{after}…”): its prefix would stop mid-word. Move it to a word's end.",
                    url,
                )
            )
    steps = study_steps(study=study)
    for monologue in study.monologues.order_by("order").select_related("recording"):
        inner = [s for s in steps[monologue.slug] if not s.ends_utterance]
        if not inner:
            continue
        if monologue_recording(monologue) is None:
            findings.append(
                Finding(
                    ERROR,
                    f"{monologue.title} has probe points inside utterances but no recording: "
                    "a prefix that ends inside an utterance is cut from the monologue's one "
                    "recording. Upload it, or remove the probe points.",
                    url,
                )
            )
            continue
        untimed = [s for s in steps[monologue.slug] if step_end_seconds(monologue, s) is None]
        if untimed:
            shown = ", ".join(str(s.number) for s in untimed[:10])
            findings.append(
                Finding(
                    ERROR,
                    f"Steps {shown} of {monologue.title} have no audio yet: the last word of "
                    "each has no time in the recording (align it, or correct the word's end).",
                    url,
                )
            )
    return findings
