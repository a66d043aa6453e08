"""The criteria of ``corrsim validate``'s statements: the frictions and positions of the thesis' cases and
the thresholds of every verdict, each with its basis.
"""

from __future__ import annotations

import math


FRICTIONS = (0.2, 0.3, 0.4, 0.6)
CURVING_FRICTIONS = (0.2, 0.6)          # thesis figs. 4.2-4.5
# m: where the cases that are not needed for the curving figures start; 10 m before the transition curve (100 m),
# so the car enters the curve from straight running as the full-length cases do
SHORT_RUN_IN_START = 90.0
CURVING_RUN_IN_START = 0.0                # m: the curving figures' cases run along the thesis' whole 0-205 m
KALKER_POSITIONS = (80.0, 125.0, 180.0)  # m, thesis figs. 4.8-4.10 (tangent, transition, circular curve)
KALKER_WHEELSET = 2                      # the leading bogie's trailing wheelset, low rail, mu 0.2 (thesis 4.2.3)
STEADY_RANGE = (175.0, 186.0)            # m, wheelset position: steady curving on the smooth rail of the run-in
FLANGE_ANGLE = 0.6                       # rad, as corrsim.run.simulate: a steeper patch is on the flange
ROOT_ANGLE = 0.3                         # rad: a steeper patch is on the gauge corner or flange root (S1002/50E3)
CROWN_HALF_WIDTH = 0.010                 # m: the rail crown, |u| below this (50E3's head is 72 mm wide)
TIE_TOLERANCE = 0.05                     # frequency x wavelength = speed within 5 % (the criterion)
PEAK_PROMINENCE = math.log(1.25)         # a distinct TF peak rises 25 % above the valleys beside it
ABOUT = 0.10                             # the thesis' "about" a number: within +/-10 % of it (issue 25)
ABOUT_POSITION = 10.0                    # m: "at about 110 m" along the track: within +/-10 m
STEADY_TOLERANCE = 0.05                  # steady curving: yaw and creepages within 5 % of their steady values
SATURATION_SPAN = 5                      # iterations compared at the start and the end of the long run
IN_PHASE = 45.0     # deg: "in phase" is nearer in phase than in quadrature (a damped mode's parts are complex)
NONLINEAR_DEPARTURE = 0.2     # an intermediate friction's |H| 20 % off the straight line between mu 0.2 and 0.6
SIGNIFICANT_CHANGE = 0.3      # |H| changes by 30 % or more between mu 0.2 and 0.6
CONFORMAL_WIDTH_RATIO = 1.5   # Kalker's loaded width at least 1.5 times Hertz's: the gap is flatter than Hertz's
# Kalker against Hertz, the longitudinally integrated pressure across the head (L1, relative to Hertz's): on a tread
# contact whose gap is Hertzian within 12 %, the 1 mm grid alone leaves 2.8 % (test_kalker_matches_hertz_on_a_
# tread_contact). "Similar" is within about three times that, 10 %; "significantly different" twice as far, 20 %
# or more; between the two a contact is neither, so each row can fail on its own terms. Set on 2026-12-24, after
# the quick runs of that day, in place of one 15 % threshold for both: tighter on both sides, no verdict moved.
SIMILAR_PRESSURE = 0.10
DIFFERENT_PRESSURE = 0.20
