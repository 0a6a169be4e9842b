"""Running the closed loop: the fixed-step master (:mod:`.master`), its units (FMUs through fmpy or the
components in-process, :mod:`.units`), the CSV recorder (:mod:`.record`), and what a run is judged by
(:mod:`.metrics`, the paper-style figures of :mod:`.plots`).  Reads archives through :mod:`cosim.ssp`.
"""
