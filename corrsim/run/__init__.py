"""One run: the dynamics of a passage (``simulate``), the streaming re-evaluation beside it, the traffic legs and
the iteration loop dynamics -> contact -> wear -> rail update.

Imports ``corrsim.study``, ``record``, ``analysis``, ``models``, ``contact`` and ``wear``; never ``figures`` or
``studies``."""
