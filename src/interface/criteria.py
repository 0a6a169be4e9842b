"""The numbers of the battery's pass criteria (issue #15): one source for the battery, its metrics and the bounds.

The battery judges a run by them (:data:`cosim.battery.criteria.PASS_CRITERIA`); the metrics count the time near
a stop with :data:`NEAR_BAND` (:mod:`cosim.engine.metrics`); the feasibility bounds (:mod:`controller.feasibility`,
:mod:`controller.reachability`, :mod:`controller.side_split`, :mod:`controller.admittance_bound`) and method 4's
clip guard (C10) take the same numbers from here.
"""
NEAR_BAND = 0.02            #: m; "near a workspace limit": the radius within this of r_i or r_e
NEAR_FRACTION = 0.01        #: at most this fraction of a run near a workspace limit
CLEARANCE_MIN = 0.05        #: m; the user's clearance to the robot (PPU and links) at least this, throughout
BOX_FRACTION = 0.05         #: at most this fraction of a run with the PPU on its box limits
HELD_BACK_FRACTION = 0.01   #: at most this fraction of a run with the user held back
