"""Markdown fragments of the bench scripts, assembled into ``docs/validation.md`` by ``report.py``.

Every ``bench/bench_<name>.py`` prints its figures and, at its end, writes one fragment
``bench/out/bench_<name>.md``: a ``## Heading`` section with a table and one line saying what was
measured and on what machine (:func:`machine`). Build the table with :func:`table`, or, for a
script whose printed output already is its table, run ``main`` inside :func:`printed_fragment`.
"""

from __future__ import annotations

import contextlib
import io
import os
import platform
import sys
from collections.abc import Iterable, Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path

OUT_DIR = Path(__file__).resolve().parent / "out"
"""Where the fragments go (gitignored)."""


def machine() -> str:
    """One line naming the machine and the moment: CPUs, load average, Python, numpy, date."""
    import numpy as np

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    when = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f"{os.cpu_count()} CPUs ({platform.machine()}), load average {load:.1f} at the end, "
            f"Python {platform.python_version()}, numpy {np.__version__}, {when}")


def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A markdown table; cells are written with ``str`` (format numbers before)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_fragment(stem: str, markdown: str) -> Path:
    """Write ``bench/out/<stem>.md`` atomically; ``markdown`` must start with a ``## `` heading.

    ``stem`` is the bench script's file stem (``Path(__file__).stem``), which ``report.py`` uses
    to order the fragments and to keep an old one when a script did not run.
    """
    text = markdown.strip() + "\n"
    if not text.startswith("## "):
        raise ValueError(f"fragment {stem!r} must start with a '## ' heading")
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    path = OUT_DIR / f"{stem}.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    print(f"fragment: {path}", file=sys.stderr)
    return path


@contextlib.contextmanager
def printed_fragment(stem: str, heading: str, what: str) -> Iterator[None]:
    """Run the body with stdout both printed and captured; on success write the captured text
    as the fragment's table (a fixed-width block) under ``heading``, after the line ``what``
    (what was measured) and the machine line."""
    buf = io.StringIO()

    class _Tee(io.TextIOBase):
        def write(self, s: str) -> int:
            buf.write(s)
            return sys.__stdout__.write(s) if sys.__stdout__ else len(s)

        def flush(self) -> None:
            if sys.__stdout__:
                sys.__stdout__.flush()

    with contextlib.redirect_stdout(_Tee()):
        yield
    if not buf.getvalue().strip():
        return  # nothing measured (e.g. a missing browser): keep the previous section
    write_fragment(stem, f"## {heading}\n\n{what} Machine: {machine()}.\n\n```text\n"
                   f"{buf.getvalue().rstrip()}\n```\n")
