"""Dataset 164: units, read (SI or an error, for FRFs) and written (SI, ahead of the modes and FRFs written out).

**Units**: SI only (m, N, s) where they matter (FRFs): a units dataset 164 other than SI (code 1, or
user-defined with length and force factors 1) is an error.  For modes units do not matter (a shape has
any scale, frequencies are in Hz), and a dataset 164 beside them is not checked.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import DataFormatError


def check_units(records, path) -> None:
    """SI or an error: a units dataset 164 must be SI (code 1, or factors 1 for length and force)."""
    for k, r in enumerate(records):
        if int(r["type"]) != 164:
            continue
        code = int(r.get("units_code", 0))
        factors = float(r.get("length", math.nan)), float(r.get("force", math.nan))
        if code == 1 or (np.allclose(factors, 1.0, rtol=1e-9, atol=0.0)):
            continue
        raise DataFormatError(f"record {k + 1} (dataset 164, units): units code {code} "
                              f"({str(r.get('units_description', '')).strip() or 'not SI'}, length factor "
                              f"{factors[0]:g}, force factor {factors[1]:g}) is not SI; export the data in SI "
                              "units (m, N, s)", path)

def prepare_si(description: str = "SI") -> dict:
    """The pyuff dictionary of a dataset 164 for SI units (code 1, factors 1), ``description`` in its text field."""
    import pyuff

    return pyuff.prepare_164(units_code=1, units_description=description, temp_mode=2, length=1.0, force=1.0,
                             temp=1.0, temp_offset=273.15)
