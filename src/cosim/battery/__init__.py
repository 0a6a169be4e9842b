"""The walk battery (``python -m cosim battery``, ``make battery``): every walk of
:data:`cosim.model.walks.WALKS` x every method of :data:`cosim.model.scenarios.METHODS` x step size x seed,
run through :func:`cosim.engine.master.simulate`, judged by :mod:`cosim.engine.metrics` and the pass
criteria of :mod:`.run`.  Uses ``engine`` and ``model``; nothing below it imports it.
"""
