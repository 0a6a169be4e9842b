"""Benchmarks (``make bench``): the closed loop in every simulator side by side (:mod:`.closed_loop`) and
study throughput with 1 and 2 workers (:mod:`.study`).  Numbers are reported, never asserted."""
