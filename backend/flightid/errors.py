"""The one exception type of flightid, with a machine-readable code and the place of the problem."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class Problem:
    """One problem found in the input: what (``code``), where (file, row, column, channel, field)."""

    code: str
    message: str
    file: str | None = None
    row: int | None = None
    column: str | None = None
    channel: str | None = None
    field: str | None = None

    def where(self) -> str:
        parts = []
        if self.file is not None:
            parts.append(f"file {self.file}")
        if self.row is not None:
            parts.append(f"row {self.row}")
        if self.column is not None:
            parts.append(f"column {self.column!r}")
        if self.channel is not None:
            parts.append(f"channel {self.channel!r}")
        if self.field is not None:
            parts.append(f"field {self.field!r}")
        return ", ".join(parts)

    def __str__(self) -> str:
        where = self.where()
        return f"[{self.code}] {where}: {self.message}" if where else f"[{self.code}] {self.message}"

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v is not None}


class FlightIdError(Exception):
    """Bad input or an impossible request. Carries one or more :class:`Problem` entries.

    The service maps it to an RFC 9457 problem document (HTTP 4xx, docs/api.md "Problem
    documents"); the command line prints it to stderr and exits with status 2. Never raised for
    programming errors. Several problems found at once: :meth:`from_problems`.

    Parameters
    ----------
    code : str
        Machine-readable code (``missing_channel``, ``bad_manifest``, ...).
    message : str
        What is wrong, for a person.
    **where
        Where: ``file``, ``row``, ``column``, ``channel``, ``field`` (:class:`Problem`).

    Returns
    -------
    FlightIdError
        ``code`` and ``problem`` are those of the first problem, ``problems`` all of them.

    Examples
    --------
    >>> import flightid as fid
    >>> err = fid.FlightIdError("missing_channel", "no pitch rate", file="flight.csv",
    ...                         channel="q")
    >>> err.code, err.problem.where()
    ('missing_channel', "file flight.csv, channel 'q'")
    >>> str(err)
    "[missing_channel] file flight.csv, channel 'q': no pitch rate"
    """

    def __init__(self, code: str, message: str, **where: Any) -> None:
        self.problems: list[Problem] = [Problem(code, message, **where)]
        super().__init__(str(self.problems[0]))

    @classmethod
    def from_problems(cls, problems: list[Problem]) -> FlightIdError:
        if not problems:
            raise ValueError("from_problems needs at least one problem")
        err = cls.__new__(cls)
        err.problems = list(problems)
        Exception.__init__(err, "; ".join(str(p) for p in problems))
        return err

    @property
    def code(self) -> str:
        return self.problems[0].code

    @property
    def problem(self) -> Problem:
        return self.problems[0]
