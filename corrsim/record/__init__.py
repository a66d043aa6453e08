"""Where a run lives: the run directory owns every path under it (config, manifest, lock, the iterations' files)
and reads back what a run recorded.

Imports ``corrsim.study`` and the foundations; nothing that computes or draws."""
