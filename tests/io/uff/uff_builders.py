"""What the UFF tests build: FRF and mode datasets (pyuff dictionaries), UFF files, a small FRF folder."""

import struct
from pathlib import Path

import numpy as np
import pyuff

DATA = Path(__file__).resolve().parents[3] / "srrr_pin" / "data"
EXAMPLE = DATA / "example_frf" / "train"
#: UFF files written by other tools, in the repository (beside them LICENSE-pyuff.txt, pyuff's MIT licence notice).
OTHER = Path(__file__).resolve().parents[2] / "data" / "uff_from_other_tools"

FREQ = 5.0 + 0.5 * np.arange(40)  # Hz, exact in the E13.5 header of an evenly spaced record


def accelerance(f, fn=20.0, zeta=0.02, m=2.0):
    """Accelerance (m/s^2/N) of a single degree of freedom."""
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    return -w ** 2 / (m * (wn ** 2 - w ** 2 + 2j * zeta * wn * w))


def dataset58(node, direction, ref=(1, 3), data=None, f=FREQ, binary=1, **fields):
    """A pyuff dataset 58 (accelerance by default), any field overridden."""
    d = dict(type=58, binary=binary, id1="test", id2="NONE", id3="NONE", id4="NONE", id5="NONE", func_type=4, ver_num=0,
             load_case_id=0, rsp_ent_name="T", rsp_node=node, rsp_dir=direction, ref_ent_name="T", ref_node=ref[0],
             ref_dir=ref[1], ord_data_type=6, num_pts=len(f), abscissa_spacing=1, abscissa_min=float(f[0]),
             abscissa_inc=float(f[1] - f[0]), z_axis_value=0.0, abscissa_spec_data_type=18,
             ordinate_spec_data_type=12, orddenom_spec_data_type=13, z_axis_spec_data_type=0,
             data=accelerance(f) * node if data is None else data, x=np.asarray(f, dtype=float))
    d.update(fields)
    d["num_pts"] = len(d["data"])
    return d


def write_uff(path, sets):
    """Write ``sets`` with pyuff (in 'add' mode to a fresh file: pyuff's 'overwrite' loses binary 58 headers)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        path.unlink()
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


SENTINEL = 12345.678  # a sample value to turn into NaN after writing (pyuff writes NaN as 0)


def with_nan(path, binary):
    """Turn the samples ``SENTINEL`` of the file into NaN, as a tool that writes NaN would."""
    raw = path.read_bytes()
    old, new = (struct.pack("<d", SENTINEL), struct.pack("<d", np.nan)) if binary else \
        (b"%20.11e" % SENTINEL, b"%20s" % b"nan")
    assert old in raw
    path.write_bytes(raw.replace(old, new))
    return path


SENSORS = "sensor,body,s,u,v,w,node\np1,platform,,0.25,0.25,0.0,1\np2,platform,,-0.25,0.25,0.0,2\n" \
          "l1bc,limb1.BC,0.5,,,,3\n"


def full_pose(binary=1):
    return [dataset58(n, d, binary=binary) for n in (1, 2, 3) for d in (1, 2, 3)]


def make_folder(tmp_path):
    """A small FRF folder: two poses of the example, three sensors at nodes 1, 2, 3, hammer at node 1 +z."""
    dst = tmp_path / "lab"
    dst.mkdir()
    lines = (EXAMPLE / "poses.csv").read_text().splitlines()
    (dst / "poses.csv").write_text("\n".join(lines[:3]) + "\n")
    (dst / "sensors.csv").write_text(SENSORS)
    for pose in ("P01", "P02"):
        write_uff(dst / "frf" / f"{pose}.uff", full_pose())
    return dst


def dataset55(freq, shape, nodes, mode=1, **fields):
    shape = np.asarray(shape)
    d = dict(model_type=1, analysis_type=2, data_ch=2, spec_data_type=8, data_type=2, n_data_per_node=3,
             load_case=1, mode_n=mode, freq=freq, modal_m=0.0, modal_damp_vis=0.0, modal_damp_his=0.0,
             node_nums=np.asarray(nodes), r1=shape[:, 0], r2=shape[:, 1], r3=shape[:, 2])
    d.update(fields)
    return pyuff.prepare_55(**d)
