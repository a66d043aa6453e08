"""Computation on rails and runs, no drawing: roughness spectra and 1/3-octave levels, transfer functions, growth,
the phase split, the mode filter and the grinding plan. Functions return result objects or plain dicts.

Imports ``corrsim.study``, ``corrsim.record`` and the kernels; never ``figures``, ``run`` or ``studies``."""
