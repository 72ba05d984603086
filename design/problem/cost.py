r"""The paper's weighted cost, normalised by the passive suspension (Table 4).

.. math::

    J(p) = w_a \frac{\mathrm{ACC}(p)}{\mathrm{ACC}_{ref}}
         + w_d \frac{\mathrm{DTL}(p)}{\mathrm{DTL}_{ref}}
         + w_s \frac{\mathrm{SWS}(p)}{\mathrm{SWS}_{ref}}

with weights :math:`(w_a, w_d, w_s)` (the paper's Table 4 is
:data:`design.paper.WEIGHTS`) and the references the
criteria of the passive car of Table 3 on the same road realisation, so
:math:`J(\text{passive}) = 1` (when the weights sum to 1). ACC is the
ISO 2631-1 :math:`W_k`-weighted RMS body acceleration by default (the paper's
section 6.1 defines ACC as "frequency weighted"); ``acc="acc"`` selects the
unweighted RMS.
"""

from dataclasses import dataclass
import math

from models.parameters import is_real

__all__ = ["Weights", "weighted_cost"]


@dataclass(frozen=True)
class Weights:
    """Weights of the normalised cost and the ACC measure.

    The paper's (Table 4) are :data:`design.paper.WEIGHTS`.
    """

    acc: float
    """Weight of the body acceleration ratio."""
    dtl: float
    """Weight of the dynamic tire load ratio."""
    sws: float
    """Weight of the suspension working space ratio."""
    measure: str = "acc_wk"
    """``"acc_wk"`` (ISO 2631-1 Wk-weighted, default), ``"acc"`` (unweighted) or
    ``"av"`` (a half car's ISO 2631-1 vibration total value of the seat, vertical
    and pitch, :mod:`models.half_car`)."""

    def __post_init__(self):
        for name in ("acc", "dtl", "sws"):
            v = getattr(self, name)
            if not (is_real(v) and math.isfinite(v) and v >= 0):
                raise ValueError(f"Weights.{name} = {v!r}: a weight must be finite and >= 0")
        if self.acc + self.dtl + self.sws <= 0:
            raise ValueError("Weights: at least one weight must be > 0")
        if self.measure not in ("acc_wk", "acc", "av"):
            raise ValueError(f"Weights.measure = {self.measure!r}: choose 'acc_wk' "
                             "(Wk-weighted), 'acc' (unweighted) or 'av' (a half car's ISO "
                             "2631-1 total value)")

    @property
    def keys(self):
        """Criteria used: (ACC key, DTL key, SWS key)."""
        return (f"{self.measure}_rms", "dtl_rms", "sws_rms")


def weighted_cost(criteria, reference, weights):
    """Normalised weighted cost from criteria dicts (numbers or CasADi symbols).

    Parameters
    ----------
    criteria, reference : mapping
        Must contain the keys of ``weights.keys``.
    weights : Weights
    """
    ka, kd, ks = weights.keys
    return (weights.acc * criteria[ka] / reference[ka]
            + weights.dtl * criteria[kd] / reference[kd]
            + weights.sws * criteria[ks] / reference[ks])
