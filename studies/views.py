"""Pages shared by every app: the staff home page and the study media files."""

import re
from pathlib import PurePosixPath

from django.contrib.auth.decorators import login_required
from django.core.files.storage import default_storage
from django.http import FileResponse, Http404, HttpRequest, HttpResponse, StreamingHttpResponse
from django.shortcuts import render

from core.byte_ranges import Unsatisfiable, byte_range
from studies.audio import AUDIO_TYPES
from studies.images import IMAGE_TYPES
from studies.import_jobs import UPLOAD_FOLDER
from studies.prefixes import PREFIX_FOLDER
from studies.scenes import PENDING_FOLDER
from studies.selectors import study_list

MEDIA_TYPES = {**IMAGE_TYPES, **AUDIO_TYPES}
_PRIVATE_FOLDERS = (f"{UPLOAD_FOLDER}/", f"{PENDING_FOLDER}/", f"{PREFIX_FOLDER}/")
# Utterance audio and monologue recordings (the folders of their models' upload_to): for the
# signed-in (researchers, annotators) only.
_SIGNED_IN_ONLY = re.compile(r"studies/[^/]+/(audio|recordings)/")
# A medium opened by its URL is a document of its own: it may show itself and its inline
# pictures, but run no script, load nothing else and share no origin with the app.
MEDIA_POLICY = (
    "sandbox; default-src 'none'; img-src 'self' data:; media-src 'self'; "
    "style-src 'unsafe-inline'; frame-ancestors 'none'"
)


@login_required
def home(request: HttpRequest) -> HttpResponse:
    """List the studies with links to each app's pages for them."""
    return render(request, "studies/home.html", {"studies": study_list(user=request.user)})


def stored_media_name(path: str) -> str | None:
    """Return path as a name in the media storage, or None if it could name anything outside it."""
    name = PurePosixPath(path)
    if (
        not path
        or name.is_absolute()
        or "\\" in path
        or "\x00" in path
        or any(part in ("..", ".") for part in path.split("/"))
        or str(name) != path
    ):
        return None
    return path


def media(request: HttpRequest, path: str) -> HttpResponse:
    """Serve an uploaded study file (scene image, audio) from the media storage, inert."""
    name = stored_media_name(path)
    # A participant never signs in: they are handed the parts they may hear through their
    # participation, and an utterance or a whole recording says more than a prefix cut inside it.
    if name is not None and _SIGNED_IN_ONLY.match(name) and not request.user.is_authenticated:
        raise Http404("No such medium.")
    return study_medium(name, range_header=request.headers.get("Range"))


def study_medium(name: str | None, *, range_header: str | None = None) -> HttpResponse:
    """Return stored study file name (or the byte range asked) as media are served, or 404."""
    # Through the storage API, so that any backend (a folder, S3) serves the same way; a name
    # that could leave the storage's root is refused before the storage sees it.
    # Uploads waiting for an import, and scenes waiting for confirmation, are the researcher's
    # data, not study media: never served.
    if name is None or name.startswith(_PRIVATE_FOLDERS) or not default_storage.exists(name):
        raise Http404("No such medium.")
    response = stored_file(name, MEDIA_TYPES.get(PurePosixPath(name).suffix.lower()), range_header)
    response["Cache-Control"] = "public, max-age=3600"
    return response


def stored_file(
    name: str, content_type: str | None, range_header: str | None = None
) -> HttpResponse:
    """Return a response streaming stored file name, or the one byte range asked, inert."""
    size = default_storage.size(name)
    try:
        part = byte_range(range_header, size)
    except Unsatisfiable:
        response = HttpResponse(status=416)
        response["Content-Range"] = f"bytes */{size}"
        return response
    stored = default_storage.open(name, "rb")
    if part is None:
        response = FileResponse(
            stored,
            as_attachment=content_type is None,
            filename=PurePosixPath(name).name,
            content_type=content_type or "application/octet-stream",
        )
    else:
        first, last = part
        stored.seek(first)
        response = StreamingHttpResponse(
            _chunks(stored, last - first + 1),
            status=206,
            content_type=content_type or "application/octet-stream",
        )
        response["Content-Length"] = str(last - first + 1)
        response["Content-Range"] = f"bytes {first}-{last}/{size}"
        if content_type is None:
            response["Content-Disposition"] = "attachment"
    response["Accept-Ranges"] = "bytes"
    response["X-Content-Type-Options"] = "nosniff"
    response["Content-Security-Policy"] = MEDIA_POLICY
    return response


def _chunks(stored, length: int, size: int = FileResponse.block_size):
    """Yield length bytes of the open stored file in blocks, then close it."""
    try:
        while length > 0:
            block = stored.read(min(size, length))
            if not block:
                break
            length -= len(block)
            yield block
    finally:
        stored.close()
