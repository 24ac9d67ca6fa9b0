"""The bundled hammer test (``srrr_pin/data/example_frf``) and its truth tables, shared by the tests."""

import csv
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_frf"


def read_truth(name: str = "truth_train.csv", damping: bool = True) -> dict:
    """pose -> the truth's modes in file order: (n, 2) [freq_hz, damping_ratio], or (n,) freq_hz."""
    out = {}
    with open(EXAMPLE / name) as fh:
        for row in csv.DictReader(fh):
            f = float(row["freq_hz"])
            out.setdefault(row["pose"], []).append((f, float(row["damping_ratio"])) if damping else f)
    return {k: np.array(v) for k, v in out.items()}
