"""Stability: the support polygon and its margins (geometry), the PCRG references (Eq. 5.1-5.3),
the PI loop on the displacement factor and the leg admittance (section 5.1, Fig. 13)."""
