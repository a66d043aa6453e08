"""The study's default values that the command line names in its help texts: one source for both
(:class:`corrsim.study.schema.StudyConfig` takes them from here). Plain values only, so that the command line can read
them without loading the study's machinery; and where the reference data packaged with corrsim lie."""

from pathlib import Path

FRICTION = 0.6           # wheel-rail friction coefficient of the reference study (thesis chapter 4)
SPEED = 30.0             # km/h, the reference curve's line speed (thesis chapter 4)
MODEL = "c20"            # the Stockholm metro C20 car (models/c20.py)
PASSES = 40000           # train passages of the reference study (thesis fig. 4.16)
PASSES_PER_ITERATION = 2000   # passages per iteration: the wear multiplier (thesis: 20 iterations of 2000)
SEED = 0                 # seed of the initial roughness
DATA = Path(__file__).parent / "data"    # ISO 3095 limit spectrum, the thesis' track targets
