"""All drawing (matplotlib is imported here only): figures of the result objects that ``analysis`` computes and
of a run directory's records.

Imports ``analysis``, ``record`` and ``study``; never ``run`` or ``studies``."""
