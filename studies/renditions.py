"""Make a rendition of Ogg or WebM audio that Safari and iOS play (AAC in M4A, studies.media)."""

import tempfile
from pathlib import Path

from studies.media import MediaError, aac_rendition


def universal_rendition(data: bytes, suffix: str) -> bytes | None:
    """Return data transcoded to AAC in M4A, or None when the transcoding fails."""
    with tempfile.TemporaryDirectory(prefix="givenness-audio-") as folder:
        source, target = Path(folder, f"in{suffix}"), Path(folder, "out.m4a")
        source.write_bytes(data)
        try:
            aac_rendition(source, target)
        except MediaError:
            # The original was checked and plays elsewhere; the readiness check names the gap.
            return None
        return target.read_bytes()


def safari_readiness(study) -> list:
    """Warn when utterances have Ogg or WebM audio with no rendition that Safari and iOS play."""
    from django.urls import reverse

    from studies.audio import NOT_UNIVERSAL, audio_kind_of_name
    from studies.models import Utterance
    from studies.readiness import WARNING, Finding

    names = Utterance.objects.filter(monologue__study=study, audio_universal="").exclude(audio="")
    unplayable = [
        n for n in names.values_list("audio", flat=True) if audio_kind_of_name(n) in NOT_UNIVERSAL
    ]
    if not unplayable:
        return []
    return [
        Finding(
            level=WARNING,
            message=(
                f"{len(unplayable)} utterance(s) have Ogg or WebM audio, which Safari and iOS do "
                "not play: participants there could not listen. Upload them again (an upload "
                "adds a rendition every browser plays), or upload MP3 or M4A instead."
            ),
            url=reverse("study-monologues", args=[study.slug]),
        )
    ]
