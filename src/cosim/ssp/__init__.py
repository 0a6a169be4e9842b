"""SSP 1.0 files: reading (:mod:`.read`), writing system structures and parameter sets (:mod:`.write`),
packing archives (:mod:`.pack`) and generating the sources in ``ssp/`` from the code (:mod:`.generate`).

All of them use the XML namespaces of :mod:`.namespace`.  Arrows: generate and pack -> write, read ->
namespace; nothing here runs a simulation.
"""
