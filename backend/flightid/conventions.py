"""Engine units, axes and sign conventions, stated once for the whole project.

Units (engine units, ``docs/formats.md`` §1)
    length ft, time s, mass slug, force lbf; angles in deg wherever people see them (records, API,
    reports) and rad inside the math; rates deg/s in records, rad/s inside the math.

Derivative units (the paper's convention, Table 2)
    u, v, w in ft/s; p, q, r in rad/s; phi, theta in rad; surfaces in deg; thrust dT in lbf.
    So ``Mde`` is rad/s^2 per deg, ``Zde`` is ft/s^2 per deg, ``Zw`` is 1/s, ``Mq`` is 1/s.

Axes
    Body axes: x forward, y right wing, z down. Angles and rates right-hand positive.
    alpha = atan(w/u), beta = asin(v/V). Fuselage station (``xcg_in``) grows aft, water line
    (``zcg_in``) grows up, both in inches.

Surfaces (positive deflection)
    de  symmetric horizontal tail, trailing edge down  -> nose-down moment, Mde < 0
    df  symmetric flaperon, trailing edge down         -> more lift, Zdf < 0
    da  asymmetric flaperon, right trailing edge down (left up) -> roll left, Lda < 0
    dh  asymmetric (differential) tail, right trailing edge down (left up) -> roll left, Ldh < 0
    dr  rudder, trailing edge left                     -> side force right, nose left, Ydr > 0, Ndr < 0
    dT  thrust along body x (lbf)

Pilot inceptors (positive)
    dlon  stick aft (pull), in   -> nose up
    dlat  stick right, in        -> roll right
    dped  right pedal, in        -> nose right
    dthrt throttle forward, deg  -> more thrust
"""

G_FTPS2: float = 32.174
"""Standard gravity, ft/s^2."""

DEG: float = 0.017453292519943295
"""One degree in radians."""

KT_TO_FTPS: float = 1.6878098571011957
"""One knot in ft/s."""

LBFT2_TO_SLUGFT2: float = 1.0 / G_FTPS2
"""Inertia in lb*ft^2 (Table 4 of the paper) to slug*ft^2."""
