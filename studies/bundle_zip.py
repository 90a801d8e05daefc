"""Study bundles as .zip files: an uploaded one unpacked with care, a study packed for download."""

import stat
import tempfile
import zipfile
from pathlib import Path, PurePosixPath
from typing import IO

from django.contrib.auth.models import AbstractBaseUser

from studies.bundles import MANIFEST, BundleError, study_export, study_import
from studies.models import Study

# An upload is hostile until proven otherwise: its size, its number of members and the bytes
# it unpacks to are all bounded (a zip bomb declares small sizes and inflates past them).
MAX_ZIP_BYTES = 200 * 1024 * 1024
MAX_MEMBERS = 2000
MAX_UNPACKED_BYTES = 500 * 1024 * 1024
CHUNK = 64 * 1024


def _member_problem(info: zipfile.ZipInfo) -> str | None:
    """Return why the member may not be unpacked, or None."""
    name = info.filename
    pure = PurePosixPath(name)
    if "\x00" in name or "\\" in name:
        return f"{name!r}: the name holds a NUL or a backslash"
    if pure.is_absolute() or name.startswith("/") or (pure.parts and ":" in pure.parts[0]):
        return f"{name!r}: an absolute path; every member must lie inside the bundle"
    if ".." in pure.parts:
        return f"{name!r}: the path climbs out of the bundle with '..'"
    # Unix zips keep the file's type in the high bits; others (and Python's) leave it out.
    kind = stat.S_IFMT(info.external_attr >> 16)
    if kind == stat.S_IFLNK:
        return f"{name!r}: a symbolic link; put the file itself in the bundle"
    if kind and kind not in (stat.S_IFREG, stat.S_IFDIR):
        return f"{name!r}: not a regular file"
    if info.flag_bits & 0x1:
        return f"{name!r}: encrypted; upload an unencrypted .zip"
    return None


def bundle_unzip(*, upload: IO[bytes], directory: Path) -> Path:
    """Unpack the .zip upload into directory and return the bundle folder, or raise BundleError."""
    try:
        archive = zipfile.ZipFile(upload)
    except (zipfile.BadZipFile, OSError, ValueError) as error:
        raise BundleError([f"The upload is not a readable .zip file ({error})."]) from None
    with archive:
        members = archive.infolist()
        if len(members) > MAX_MEMBERS:
            raise BundleError(
                [f"The .zip holds {len(members)} members; at most {MAX_MEMBERS} are accepted."]
            )
        problems = [p for p in map(_member_problem, members) if p]
        declared = sum(info.file_size for info in members)
        if declared > MAX_UNPACKED_BYTES:
            problems.append(
                f"The .zip unpacks to {declared // 2**20} MB; at most "
                f"{MAX_UNPACKED_BYTES // 2**20} MB are accepted."
            )
        if problems:
            raise BundleError(problems)
        root = Path(directory).resolve()
        unpacked = 0
        for info in members:
            target = (root / info.filename).resolve()
            if not target.is_relative_to(root):
                raise BundleError([f"{info.filename!r}: the path leads outside the bundle"])
            folder = target if info.is_dir() else target.parent
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except (FileExistsError, NotADirectoryError):
                raise BundleError([_clash(info.filename)]) from None
            except OSError as error:
                raise BundleError([f"{info.filename!r} cannot be unpacked ({error})."]) from None
            if info.is_dir():
                continue
            if target.is_dir():
                raise BundleError([_clash(info.filename)])
            written = 0
            try:
                with archive.open(info) as source, target.open("xb") as sink:
                    while chunk := source.read(CHUNK):
                        written += len(chunk)
                        unpacked += len(chunk)
                        # The declared sizes were checked; the bytes themselves are counted too.
                        if written > info.file_size or unpacked > MAX_UNPACKED_BYTES:
                            raise BundleError(
                                [f"{info.filename!r} inflates past its declared size; refused."]
                            )
                        sink.write(chunk)
            except FileExistsError:
                raise BundleError([f"{info.filename!r}: the .zip holds it twice"]) from None
            except (zipfile.BadZipFile, OSError, EOFError, NotImplementedError) as error:
                raise BundleError([f"{info.filename!r} cannot be unpacked ({error})."]) from None
    return _bundle_folder(root)


def _clash(name: str) -> str:
    """Return the problem of a member whose path needs a file and a folder of one name."""
    return f"{name!r}: the .zip holds a file and a folder of the same name on this path"


def _bundle_folder(root: Path) -> Path:
    """Return the folder holding study.json: the root, or the one folder a zipped folder makes."""
    if (root / MANIFEST).exists():
        return root
    entries = [entry for entry in root.iterdir() if entry.name != "__MACOSX"]
    if len(entries) == 1 and entries[0].is_dir() and (entries[0] / MANIFEST).exists():
        return entries[0]
    raise BundleError(
        [f"The .zip has no {MANIFEST} at its top level (nor in a single folder at the top)."]
    )


def study_import_zip(
    *, upload: IO[bytes], slug: str | None = None, owner: AbstractBaseUser | None = None
) -> Study:
    """Import the bundle in the .zip upload as a new study owned by owner; all or nothing."""
    with tempfile.TemporaryDirectory(prefix="bundle-import-") as directory:
        folder = bundle_unzip(upload=upload, directory=Path(directory))
        return study_import(directory=folder, slug=slug, owner=owner)


def study_export_zip(*, study: Study, stream: IO[bytes]) -> None:
    """Write study's bundle, as study_export makes it, as a .zip into stream."""
    with tempfile.TemporaryDirectory(prefix="bundle-export-") as directory:
        folder = Path(directory)
        study_export(study=study, directory=folder)
        with zipfile.ZipFile(stream, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for path in sorted(folder.rglob("*")):
                if path.is_file():
                    archive.write(path, path.relative_to(folder).as_posix())
