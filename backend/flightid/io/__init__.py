"""Flight records (CSV, HDF5) and the campaign manifest: ``record-format.md``.

The names below are loaded on first use (PEP 562), so ``flightid inspect``, which reads records
only, does not import the manifest code and its TOML writer.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOME = {
    **dict.fromkeys(("Aircraft", "Campaign", "IdentificationSpec", "RecordEntry", "TestPoint",
                     "load_campaign", "validate_campaign", "write_campaign"), "campaign"),
    **dict.fromkeys(("DEFAULT_MAX_BYTES", "Code", "FileColumns", "Record", "file_columns",
                     "read_csv", "read_hdf5", "read_records", "write_csv", "write_hdf5",
                     "write_record"), "records"),
}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module 'flightid.io' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"flightid.io.{_HOME[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
