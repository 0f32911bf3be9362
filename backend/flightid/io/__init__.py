"""Flight records (CSV, HDF5) and the campaign manifest: ``record-format.md``."""

from flightid.io.campaign import (
    Aircraft,
    Campaign,
    IdentificationSpec,
    RecordEntry,
    TestPoint,
    load_campaign,
    validate_campaign,
    write_campaign,
)
from flightid.io.records import (
    DEFAULT_MAX_BYTES,
    Code,
    FileColumns,
    Record,
    file_columns,
    read_csv,
    read_hdf5,
    read_records,
    write_csv,
    write_hdf5,
    write_record,
)

__all__ = [
    "Aircraft", "Campaign", "Code", "DEFAULT_MAX_BYTES", "FileColumns", "IdentificationSpec",
    "Record", "RecordEntry", "TestPoint", "file_columns", "load_campaign", "read_csv", "read_hdf5",
    "read_records", "validate_campaign", "write_campaign", "write_csv", "write_hdf5",
    "write_record",
]
