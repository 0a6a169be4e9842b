"""Parameter studies: how well the prepositioner does across user motions, locally or on Dask.

A study file (TOML, see ``docs/studies.md`` and ``studies/*.toml``) names an
``.ssp``, the parameters that vary (a grid, zipped lists and random samples),
the seeds per point, the metrics to keep and the experiment.  :func:`run_study`
expands it into runs, each identified by a run id derived from its varied
parameters and seed, and executes them

* in worker processes on this machine (``workers=N``; pythonfmu embeds one
  interpreter per process, so runs never share a process), or
* on a Dask distributed cluster (``scheduler="tcp://host:8786"`` or a
  ``distributed.Client``); the ``.ssp`` is shipped to the workers, which need
  this project installed.

Every finished run is appended to ``<out>/journal.jsonl`` (one JSON line,
flushed and synced) by the coordinating process, and the results table
(``results.parquet`` and ``results.csv``, one row per run, sorted by run id)
is rebuilt from the journal.  A study started again skips the runs already in
the journal, so an interrupted study loses no finished run and repeats none.
A run that fails (a refused parameter, a path that leaves the floor) is
recorded with its error and the study goes on.

:func:`recommend` turns a finished study into parameter recommendations per
class of user motion (bands of path curvature and walking speed): the tuned
values that maximise the worst-case margin to the workspace limits while
keeping the user clearance positive, as a table and as ``.ssv`` parameter sets.

Modules, one job each (each imports only modules before it in this list): :mod:`.params` (names, types, exact override
text), :mod:`.spec` (the TOML schema), :mod:`.expand` (runs and their parameters), :mod:`.execute`
(one run in a worker), :mod:`.executors` (serial, local processes, Dask), :mod:`.journal`,
:mod:`.tables`, :mod:`.plots`, :mod:`.recommend`, :mod:`.run` (:func:`run_study`, the whole study).
The command line is :mod:`cosim.cli.study`; the benchmark :mod:`cosim.bench.study`.
"""
from .recommend import recommend
from .run import run_study
from .spec import load_study

__all__ = ["load_study", "recommend", "run_study"]
