"""Quarter-car suspension models, road inputs and comfort weighting."""

from .active import active, active_pi
from .hydropneumatic import HydropneumaticParameters, hydropneumatic
from .model import OUTPUTS, Model
from .parameters import ActiveParameters, PassiveParameters, TwinParameters
from .passive import passive
from .semi_active import semi_active
from .twin import twin

MODELS = {"passive": passive, "twin": twin, "active": active_pi,
          "hydropneumatic": hydropneumatic, "semi_active": semi_active}
"""Factories by the name used on the command line (``active`` = PI closed loop,
``semi_active`` = the continuously variable damper, skyhook by default)."""

__all__ = ["active", "active_pi", "passive", "twin", "hydropneumatic", "semi_active", "Model",
           "OUTPUTS",
           "MODELS", "ActiveParameters", "HydropneumaticParameters", "PassiveParameters",
           "TwinParameters"]
