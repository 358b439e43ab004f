"""Finger presets beside the paper's (ChainParams.paper(): point masses, l = 6/6/5 cm, m = 50/50/30 g).

:func:`anthropometric_index_finger` builds the index finger of a hand of given length:

- segment lengths from hand length with the ratios of Buchholz, Armstrong & Goldstein (1992),
  "Anthropometric data for describing the kinematics of the human hand", Ergonomics 35(3): 261-273
  (index finger: proximal 0.245, middle 0.143, distal 0.097 of hand length);
- each phalanx a uniform solid cylinder of its length and of a given diameter, with the density of the
  hand segment from Dempster (1955) as tabulated by Winter (2009), "Biomechanics and Motor Control of Human
  Movement", 4th ed., Table 4.1: 1.16 kg/l. Mass m = rho pi d^2 l / 4, centre of mass at mid-length,
  inertia about it (transverse axis: the finger flexes in its sagittal plane) I = m (3 r^2 + l^2) / 12.

The diameters are the part without a cited table: they default to 2.0, 1.8 and 1.6 cm (proximal, middle,
distal; an adult index finger), and should be measured on the subject being modelled (calipers at each
phalanx's midpoint) and passed in. The resulting masses (about 17, 8 and 4 g for a 19 cm hand) are well
below the paper's 50/50/30 g, and the mass sits at mid-segment rather than at the distal joint.
"""
from __future__ import annotations

import math

import numpy as np

from ._core import ChainParams

BUCHHOLZ_INDEX_RATIOS = (0.245, 0.143, 0.097)  # proximal, middle, distal phalanx / hand length
HAND_DENSITY_KG_M3 = 1160.0  # Dempster (1955) via Winter (2009) Table 4.1, hand
DEFAULT_DIAMETERS_M = (0.020, 0.018, 0.016)


def anthropometric_index_finger(hand_length_m: float = 0.19, diameters_m=DEFAULT_DIAMETERS_M,
                                density_kg_m3: float = HAND_DENSITY_KG_M3) -> ChainParams:
    """The 3-link index finger (MCP, PIP, DIP) of a hand `hand_length_m` long (wrist crease to the tip of the
    middle finger; adults roughly 0.16-0.21 m) as ChainParams: lengths, masses, centres of mass and inertias
    as the module docstring derives them. Raises ValueError naming the argument for a bad value."""
    for name, v in (("hand_length_m", hand_length_m), ("density_kg_m3", density_kg_m3)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"anthropometric_index_finger: {name} must be a finite number > 0, got {v!r}")
    d = np.asarray(diameters_m, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ValueError(f"anthropometric_index_finger: diameters_m must be 3 finite numbers > 0, got {diameters_m!r}")
    lengths = hand_length_m * np.asarray(BUCHHOLZ_INDEX_RATIOS)
    masses = density_kg_m3 * math.pi * d**2 / 4 * lengths
    inertias = masses * (3 * (d / 2) ** 2 + lengths**2) / 12
    p = ChainParams.paper()
    p.lengths = lengths
    p.masses = masses
    p.com_offsets = lengths / 2
    p.inertias = inertias
    return p
