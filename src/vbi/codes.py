"""Design-code dynamic allowances, to compare simulated amplification with.

- AASHTO LRFD Bridge Design Specifications, art. 3.6.2.1: dynamic load allowance
  ``IM = 33 %`` of the static truck effect (all limit states but fatigue), i.e. a dynamic
  amplification of 1.33.
- Chinese JTG D60-2015, art. 4.3.2: impact factor ``mu = 0.1767 ln f - 0.0157`` for the
  bridge's fundamental frequency ``1.5 Hz <= f <= 14 Hz``; ``mu = 0.05`` below 1.5 Hz and
  ``0.45`` above 14 Hz. The amplification is ``1 + mu``.

The simulated dynamic amplification (``vbi.study``) is the maximum absolute midspan
displacement over the static midspan deflection of the same axle loads, so its code
counterpart is ``1 + IM`` or ``1 + mu``.
"""

from __future__ import annotations

import numpy as np

AASHTO_IM = 0.33  # AASHTO LRFD art. 3.6.2.1, Table 3.6.2.1-1


def jtg_d60_impact_factor(frequency: float | np.ndarray) -> np.ndarray:
    """JTG D60-2015 impact factor ``mu`` for the fundamental frequency ``f`` [Hz] -> [1]."""
    f = np.asarray(frequency, dtype=float)
    middle = 0.1767 * np.log(np.clip(f, 1.5, 14.0)) - 0.0157
    return np.where(f < 1.5, 0.05, np.where(f > 14.0, 0.45, middle))


def code_amplifications(first_frequency: float) -> dict[str, float]:
    """Dynamic amplification ``1 + allowance`` of each code for a bridge of ``first_frequency`` [Hz]."""
    return {
        "AASHTO LRFD (IM = 33%)": 1.0 + AASHTO_IM,
        f"JTG D60 (mu = {float(jtg_d60_impact_factor(first_frequency)):.3f})": 1.0
        + float(jtg_d60_impact_factor(first_frequency)),
    }
