"""A second vehicle model for ``corrsim simulate --model examples/vehicle_stiff_bogie.py``.

A variant of the default C20-like car with a longer, stiffer bogie (wheelbase 2.2 m, longitudinal primary
stiffness 40 MN/m: poorer steering in the curve) and all wheelsets rigid. It shows the builder interface of
:mod:`models.vehicle`: a module with ``PARAMETERS`` and ``build(builder, parameters)``; this one describes its
car with the same layout as the default model and changes its parameters.
"""

from models import c20

PARAMETERS = dict(c20.PARAMETERS, half_wheelbase=1.10, primary_stiffness=(40e6, 8e6, 1.2e6, 0.0, 0.0, 0.0),
                  flexible_leading_bogie=False)
# the same car, the same physical ranges of its parameters (checked when a study is built)
PARAMETER_RANGES = c20.PARAMETER_RANGES


def build(builder, parameters):
    """Same structure as the default car (car body, two bogies, four wheelsets, primary and secondary springs)."""
    c20.build(builder, parameters)
