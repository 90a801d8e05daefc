"""Make a rendition of Ogg or WebM audio that Safari and iOS play (AAC in M4A), when ffmpeg is installed."""

import shutil
import subprocess
import tempfile
from pathlib import Path

from studies.audio import AudioError, audio_duration

# ffmpeg is optional: without it the readiness check warns that such audio will not play on
# Safari and iOS, instead of the app refusing it.
FFMPEG_SECONDS = 120


def ffmpeg_path() -> str | None:
    """Return the ffmpeg executable on PATH, or None when it is not installed."""
    return shutil.which("ffmpeg")


def universal_rendition(data: bytes, suffix: str) -> bytes | None:
    """Return data transcoded to AAC in M4A, or None when ffmpeg is missing or fails."""
    ffmpeg = ffmpeg_path()
    if ffmpeg is None:
        return None
    with tempfile.TemporaryDirectory(prefix="givenness-audio-") as folder:
        source, target = Path(folder, f"in{suffix}"), Path(folder, "out.m4a")
        source.write_bytes(data)
        command = [
            ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-i", str(source),
            "-vn", "-map_metadata", "-1", "-c:a", "aac", "-b:a", "128k",
            "-movflags", "+faststart", str(target),
        ]  # fmt: skip
        try:
            subprocess.run(command, check=True, capture_output=True, timeout=FFMPEG_SECONDS)
            rendition = target.read_bytes()
            audio_duration(rendition, "rendition.m4a")
        except (OSError, subprocess.SubprocessError, AudioError):
            return None
    return rendition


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
                "not play: participants there could not listen. Upload MP3 or M4A instead, or "
                "install ffmpeg on the server (apt-get install ffmpeg) and upload them again, "
                "which adds a rendition every browser plays."
            ),
            url=reverse("study-monologues", args=[study.slug]),
        )
    ]
