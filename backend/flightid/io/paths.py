"""The one rule for file names that come from outside: a manifest's ``file``, an upload's
filename, a zip member, the file names of a manifest embedded in an HDF5 upload.

Such a name is a path relative to a folder the caller owns (the manifest's folder, an upload's
scratch folder). It is refused with ``unsafe_path`` when it is absolute (``/x``, ``\\x``, ``C:``),
has a ``..`` part, holds a NUL or another control character, does not encode as UTF-8, is too long
for a file system, or when the path it names, symlinks resolved, lies outside the folder. Nothing
is rewritten: a name either stays what the client meant or is refused.
"""

from __future__ import annotations

import os
import re
import unicodedata
from pathlib import Path, PurePosixPath
from typing import Any

from flightid.errors import FlightIdError

UNSAFE_PATH = "unsafe_path"
MAX_PART_BYTES = 255
MAX_NAME_BYTES = 1024
_DRIVE = re.compile(r"^[A-Za-z]:")


def _refuse(name: str, reason: str, where: dict[str, Any]) -> FlightIdError:
    where = {"file": name} | where
    return FlightIdError(UNSAFE_PATH, f"unsafe file name {name!r}: {reason}", **where)


def safe_name(name: Any, **where: Any) -> str:
    """``name`` as a relative POSIX path (backslashes read as separators, ``.`` and empty parts
    dropped), or ``FlightIdError(unsafe_path)``; ``where`` (``file``, ``field``) places the
    problem (``file`` defaults to the name itself)."""
    if not isinstance(name, str):
        raise FlightIdError(UNSAFE_PATH, f"a file name must be a string, got {type(name).__name__}",
                            **where)
    if any(unicodedata.category(c) == "Cc" for c in name):
        raise _refuse(name, "it holds a NUL or another control character", where)
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        raise _refuse(name, "it is not valid UTF-8", where) from None
    text = name.replace("\\", "/")
    if text.startswith("/") or _DRIVE.match(text):
        raise _refuse(name, "absolute paths are not allowed; give it relative to the manifest's "
                      "folder", where)
    parts = [p for p in text.split("/") if p not in ("", ".")]
    if ".." in parts:
        raise _refuse(name, "'..' is not allowed in a path", where)
    if not parts:
        raise _refuse(name, "it names no file", where)
    if size > MAX_NAME_BYTES or any(len(p.encode("utf-8")) > MAX_PART_BYTES for p in parts):
        raise _refuse(name, f"longer than {MAX_PART_BYTES} bytes per part or {MAX_NAME_BYTES} in "
                      "all", where)
    return "/".join(parts)


def inside(root: str | os.PathLike[str], name: Any, **where: Any) -> Path:
    """``root / name`` for a name that passes :func:`safe_name` and whose path, with every
    symlink resolved, stays under ``root`` (also resolved); else ``FlightIdError(unsafe_path)``.
    The path returned is the resolved one (it need not exist)."""
    rel = safe_name(name, **where)
    try:
        base = Path(root).resolve()
        path = (base / PurePosixPath(rel)).resolve()
    except (OSError, RuntimeError):  # a symlink loop
        raise _refuse(name, "its symbolic links cannot be resolved", where) from None
    if not path.is_relative_to(base):
        raise _refuse(name, "it leads outside its folder (through a symbolic link)", where)
    return path
