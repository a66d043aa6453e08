"""The one rule for a wheel-rail friction coefficient, wherever one enters: a study, a contact case, a kernel.

A coefficient is a finite number in [0, :data:`MAX_FRICTION`]. Zero is a frictionless contact: a normal problem,
or creep forces of zero, which a contact case and the kernels that compute forces accept. What needs frictional
work (a study's wear, the Kalker re-evaluation's Archard depth) refuses it: with mu = 0 nothing wears."""

import math

# dry steel on steel lies near 0.6 (the thesis' range is 0.2-0.6, sanded rails reach about 0.8); a coefficient
# above 2 is no wheel-rail contact
MAX_FRICTION = 2.0


def friction_problem(value, name: str = "friction coefficient", frictionless: bool = True) -> str | None:
    """None where ``value`` is a usable friction coefficient, else one line naming ``name`` and the range;
    ``frictionless``: whether 0 is allowed."""
    try:
        mu = float(value)
    except (TypeError, ValueError):
        return f"{name} must be a number, got {value!r}"
    low = "[0" if frictionless else "(0"
    if not (math.isfinite(mu) and (mu >= 0.0 if frictionless else mu > 0.0) and mu <= MAX_FRICTION):
        return f"{name} must lie in {low}, {MAX_FRICTION:g}], got {value}"
    return None
