"""flightid: closed-loop flight-test identification, CIFER style.

The engine is a plain library: records -> frequency responses -> point models -> stitched model.
It imports nothing of the service (``flightid.api``, ``flightid.db``, ``flightid.jobs``).
Sign conventions and engine units are stated once, in :mod:`flightid.conventions`.

``import flightid as fid`` gives the public names of :data:`__all__` (docs/api.md, "Library");
each is imported from its module on first use, so ``import flightid`` loads neither numpy's
friends (scipy, numba, h5py) nor the service.
"""

from typing import TYPE_CHECKING

__version__ = "0.1.0"

# public name -> the module that defines it (the only code allowed here: no logic in __init__)
_PUBLIC: dict[str, str] = {
    # flight records and campaign manifests
    "Record": "flightid.io.records",
    "read_records": "flightid.io.records",
    "Campaign": "flightid.io.campaign",
    "load_campaign": "flightid.io.campaign",
    "validate_campaign": "flightid.io.campaign",
    # frequency responses and the Joint Input/Output method
    "FrequencyResponse": "flightid.spectral.response",
    "frequency_responses": "flightid.spectral",
    "jio_responses": "flightid.spectral.jio",
    # point models: structure, frequency-domain fit, transient path, verification
    "longitudinal_structure": "flightid.identify.structures",
    "fit_point_model": "flightid.identify.derivid",
    "determine_structure": "flightid.identify.derivid",
    "transient_record": "flightid.identify.fourier",
    "transient_fit": "flightid.identify.output_error",
    "verify": "flightid.identify.verify",
    # the stitched full-envelope model
    "build_tables": "flightid.stitch.tables",
    "StitchedModel": "flightid.stitch.model",
    # the whole campaign, its typed result and the error type
    "run_pipeline": "flightid.pipeline",
    "PipelineResult": "flightid.results",
    "PointModel": "flightid.results",
    "FlightIdError": "flightid.errors",
}

__all__ = list(_PUBLIC)

if TYPE_CHECKING:  # the same names for type checkers (``as``: re-exported); the test keeps them equal
    from flightid.errors import FlightIdError as FlightIdError
    from flightid.identify.derivid import determine_structure as determine_structure
    from flightid.identify.derivid import fit_point_model as fit_point_model
    from flightid.identify.fourier import transient_record as transient_record
    from flightid.identify.output_error import transient_fit as transient_fit
    from flightid.identify.structures import longitudinal_structure as longitudinal_structure
    from flightid.identify.verify import verify as verify
    from flightid.io.campaign import Campaign as Campaign
    from flightid.io.campaign import load_campaign as load_campaign
    from flightid.io.campaign import validate_campaign as validate_campaign
    from flightid.io.records import Record as Record
    from flightid.io.records import read_records as read_records
    from flightid.pipeline import run_pipeline as run_pipeline
    from flightid.results import PipelineResult as PipelineResult
    from flightid.results import PointModel as PointModel
    from flightid.spectral import frequency_responses as frequency_responses
    from flightid.spectral.jio import jio_responses as jio_responses
    from flightid.spectral.response import FrequencyResponse as FrequencyResponse
    from flightid.stitch.model import StitchedModel as StitchedModel
    from flightid.stitch.tables import build_tables as build_tables


def __getattr__(name: str) -> object:
    if name not in _PUBLIC:
        raise AttributeError(f"module 'flightid' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(_PUBLIC[name]), name)


def __dir__() -> list[str]:
    return sorted({*globals(), *_PUBLIC})
