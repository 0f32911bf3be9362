"""Linear models: the general DERIVID form (``statespace``), modal analysis (``modes``) and
nondimensional derivatives (``nondim``). docs/method.md §8.1; Table 3 and Fig. 31 of the paper."""

from flightid.linear.modes import Mode, name_modes
from flightid.linear.statespace import StateSpaceModel

__all__ = ["Mode", "StateSpaceModel", "name_modes"]
