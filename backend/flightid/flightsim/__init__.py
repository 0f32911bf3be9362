"""The synthetic flight test: truth airframe (airframe.py, aero.py) and, on top of it, the flight
control system, maneuvers, sensors and the campaign writer. Modes are named by
:func:`flightid.linear.modes.name_modes` (the one implementation)."""

from flightid.flightsim.aero import AeroParams
from flightid.flightsim.airframe import (
                                         CONTROL_NAMES,
                                         LAT_INPUTS,
                                         LAT_OUTPUTS,
                                         LAT_STATES,
                                         LON_INPUTS,
                                         LON_OUTPUTS,
                                         LON_STATES,
                                         MACH_MAX,
                                         RIGID_INPUT_NAMES,
                                         STATE_NAMES,
                                         Airframe,
                                         AirframeTrim,
                                         LinearAirframe,
)

__all__ = ["AeroParams", "Airframe", "CONTROL_NAMES", "LAT_INPUTS", "LAT_OUTPUTS", "LAT_STATES",
           "LON_INPUTS", "LON_OUTPUTS", "LON_STATES", "LinearAirframe", "MACH_MAX",
           "RIGID_INPUT_NAMES", "STATE_NAMES", "AirframeTrim"]
