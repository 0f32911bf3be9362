"""The synthetic flight test: truth airframe (airframe.py, aero.py) and, on top of it, the flight
control system, maneuvers, sensors and the campaign writer."""

from flightid.flightsim.aero import AeroParams
from flightid.flightsim.airframe import (CONTROL_NAMES, LAT_INPUTS, LAT_OUTPUTS, LAT_STATES,
                                         LON_INPUTS, LON_OUTPUTS, LON_STATES, MACH_MAX,
                                         RIGID_INPUT_NAMES, STATE_NAMES, Airframe,
                                         LinearAirframe, Mode, Trim, name_modes)

__all__ = ["AeroParams", "Airframe", "CONTROL_NAMES", "LAT_INPUTS", "LAT_OUTPUTS", "LAT_STATES",
           "LON_INPUTS", "LON_OUTPUTS", "LON_STATES", "LinearAirframe", "MACH_MAX", "Mode",
           "RIGID_INPUT_NAMES", "STATE_NAMES", "Trim", "name_modes"]
