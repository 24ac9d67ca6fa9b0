"""Dataset 2411: nodes in double precision, read (as pyuff gives them: the fields of dataset 15) and
written (the geometry of the modes written out)."""

from __future__ import annotations

import numpy as np

from . import dataset15


def nodes_of(record: dict) -> tuple:
    """The nodes of one dataset 2411 record: ``(node_nums, xyz, disp_cs)`` as :func:`dataset15.nodes_of`
    (pyuff reads both datasets into the same fields)."""
    return dataset15.nodes_of(record)


def prepare(nodes, positions) -> dict:
    """The pyuff dictionary of a dataset 2411: ``nodes`` (N,) at ``positions`` (N, 3), global coordinate
    systems (0) for definition and displacements, colour 8."""
    import pyuff

    nodes = np.asarray(nodes, dtype=int)
    positions = np.asarray(positions, dtype=float)
    return pyuff.prepare_2411(node_nums=nodes, def_cs=np.zeros(nodes.size, dtype=int),
                              disp_cs=np.zeros(nodes.size, dtype=int), color=np.full(nodes.size, 8, dtype=int),
                              x=positions[:, 0], y=positions[:, 1], z=positions[:, 2])
