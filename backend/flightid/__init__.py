"""flightid: closed-loop flight-test identification, CIFER style.

The engine is a plain library: records -> frequency responses -> point models -> stitched model.
It imports nothing of the service (``flightid.api``, ``flightid.db``, ``flightid.jobs``).
Sign conventions and engine units are stated once, in :mod:`flightid.conventions`.
"""

__version__ = "0.1.0"
