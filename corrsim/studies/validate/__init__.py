"""``corrsim validate``: chapter 4 of the seed thesis re-run with corrsim, figure by figure, with a verdict.

What it runs (every run a normal, resumable ``corrsim iterate`` run directory under ``OUT/runs/``):

* one iteration (2000 passages) per case, flexible and rigid wheelsets at mu = 0.2, 0.3, 0.4 and 0.6, each
  followed by ``corrsim modes coupled`` about its run-in's end (``modes.json``): the transfer functions of
  figs. 4.11-4.15 and the coupled modes of figs. 4.6-4.7 that each peak is tied to. The two flexible cases at
  mu 0.2 and 0.6 run in from the start of the track (0 m): their run-in histories give the curving of
  figs. 4.2-4.5; the others run in from :data:`SHORT_RUN_IN_START`, well inside the tangent, to save time
  (steady curving is reached near 170 m either way);
* the Kalker re-evaluation of single contacts of the trailing wheelset at 80, 125 and 180 m, mu 0.2, against
  the Hertz ellipse of the dynamics (figs. 4.8-4.10);
* without ``quick``: the reference study, 40,000 passages (fig. 4.16), or an existing complete run of it.

Cases run on a process pool (``workers``; each run uses one process). The package, in the order of the flow:
:mod:`~corrsim.studies.validate.criteria` (every threshold with its basis), :mod:`~corrsim.studies.validate.cases`
(the runs), :mod:`~corrsim.studies.validate.measures` (what is measured in them),
:mod:`~corrsim.studies.validate.statements` and :mod:`~corrsim.studies.validate.tf_statements` (the verdicts),
:mod:`~corrsim.studies.validate.markdown` (``report.md``) and :mod:`~corrsim.studies.validate.workflow`
(:func:`~corrsim.studies.validate.workflow.run_validation`, the whole of it). Computation and drawing are apart:
the functions return plain data (dicts, DataFrames), :mod:`corrsim.figures.validation` draws them. The
statements compare with what the thesis' text says of each figure (its figures carry no numbers in the text),
so most verdicts are on trends and ranges, each stated with its criterion.
"""
