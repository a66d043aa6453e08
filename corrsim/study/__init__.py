"""What is studied: the study config (its schema, reading and writing TOML, the one source of every value), the
:class:`~corrsim.study.study.Study` built from it (car, track, profiles), the curve's layout and the rail state.

Imports ``contact``, ``models`` and the package's foundations (``corrsim.errors``, ``defaults``, ``store``); no
other room of ``corrsim``."""
