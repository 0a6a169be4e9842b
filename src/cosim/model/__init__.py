"""What is simulated, as plain data: the component catalogue and wiring (:mod:`.system`), the paper's
scenarios as parameter sets (:mod:`.scenarios`), and the signal table generated from them
(:mod:`.signal_doc`).  Knows nothing of FMI, SSP files or masters; everything else reads it.
"""
