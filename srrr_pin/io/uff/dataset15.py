"""Dataset 15: nodes in single precision (number, coordinate systems, colour, position).

Read only (the modes written out carry their geometry as dataset 2411); the geometry of a file,
from datasets 15 and 2411 alike, is :func:`srrr_pin.io.uff.files.uff_geometry`.
"""

from __future__ import annotations

import numpy as np


def nodes_of(record: dict) -> tuple:
    """The nodes of one dataset 15 record as pyuff reads it.

    Returns
    -------
    node_nums : ndarray of int, shape (N,)
    xyz : ndarray, shape (N, 3)
        Positions in the file's units, in each node's definition coordinate system.
    disp_cs : ndarray of int, shape (N,)
        Displacement coordinate system of each node (0: global).
    """
    xyz = np.column_stack([np.asarray(record[c], dtype=float) for c in "xyz"])
    return np.asarray(record["node_nums"]), xyz, np.asarray(record["disp_cs"])
