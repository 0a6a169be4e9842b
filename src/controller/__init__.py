"""Controllers of the semi-mobile haptic interface (Sec. III): admittance control and PPU prepositioning."""
from .admittance import AdmittanceController
from .prepositioner import Prepositioner

__all__ = ["AdmittanceController", "Prepositioner"]
