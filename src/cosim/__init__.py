"""Co-simulation of the semi-mobile haptic interface: SSP files, masters, third-party masters, studies, CLI.

Sub-packages, by concern; imports point down this list, never up:

==============  ===================================================================================
``cli``         ``python -m cosim ...``: parses arguments and dispatches, nothing else
``bench``       ``make bench``: the closed loop in every simulator, study throughput
``study``       parameter studies: study files, runs, executors, journal, tables, plots, recommendations
``battery``     the walk battery: every walk x method x step x seed, its table, figures, pass criteria
``thirdparty``  the same archives in libcosim and Ecos, our master with their clocks, the vendor swap
``engine``      the master, its units (FMU or in-process), the CSV recorder, metrics, run plots
``ssp``         SSP 1.0 files: reading, writing, packing archives, generating ``ssp/`` from the code
``model``       the component catalogue, the wiring, the scenarios, the signal table
==============  ===================================================================================

:mod:`cosim.errors` (the errors reported as one ``error:`` line) is used by all of them.
"""
