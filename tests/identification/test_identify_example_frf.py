"""Identification of the bundled lab example (``srrr_pin/data/example_frf``): binary UFF 58 FRFs per pose,
a hammer at p1 z, against the true frequencies and damping ratios of ``truth_train.csv``.

The FRFs are read by the project's reader (``srrr_pin.io.uff.read_frf_folder``) from the bundled copy
``srrr_pin/data/example_frf``.  The truth lists the six lowest modes of each pose; a mode is **excited**
when its peak FRF contribution over all channels is at least ``SNR_WEAK`` (10) times the misfit around
its resonance, measured by the identification's own function (``excitation``) on an LSFD fit with the
*true* poles (one pole for true modes closer than 0.2 %, e.g. a repeated pair; plus the identified
poles above the sixth true mode, which the truth does not list).  True modes closer than their
half-power bandwidth (``|f_i - f_j| < 2 zeta f``, e.g. the repeated pairs of the symmetric poses) form
one group: with one reference such a group can be one identified mode.  Asserted per pose:

* every identified mode up to the sixth true frequency is within 0.2 % of a true mode (no
  computational or spurious mode);
* its damping ratio within 10 % of that mode's when that mode is excited or the identified one is not
  flagged weak;
* every excited group is identified (one of its modes within 0.2 %).
"""

import functools

import numpy as np
import pytest
from example_frf import EXAMPLE, read_truth
from frf_synthetic import truth_excitation

from srrr_pin.identification import identify_pose
from srrr_pin.identification.identify import SNR_WEAK
from srrr_pin.io.uff import read_frf_folder

BAND = (10.0, 220.0)


@functools.lru_cache(maxsize=1)
def frf_data():
    """The training FRF folder, read by the project's UFF reader."""
    return read_frf_folder(EXAMPLE / "train")


def groups(f, zeta) -> list:
    """Indices of true modes closer than their half-power bandwidth, chained, ascending."""
    out = [[0]]
    for k in range(1, len(f)):
        if f[k] - f[k - 1] < 2.0 * zeta[k] * f[k]:
            out[-1].append(k)
        else:
            out.append([k])
    return out


def assess(pose: str):
    """Identify ``pose``; return (identified, truth (n, 2), excitation (n,), groups)."""
    truth = read_truth()[pose]
    fs = frf_data().frfs[pose]
    idf = identify_pose(fs, *BAND)
    f, z = truth[:, 0], truth[:, 1]
    above = idf.freq_hz > f.max() * 1.002
    uniq = np.r_[True, np.diff(f) > 0.002 * f[1:]]  # one pole for modes closer than the frequency tolerance
    snr_u = truth_excitation(fs, np.r_[f[uniq], idf.freq_hz[above]], np.r_[z[uniq], idf.damping[above]],
                             *BAND)[:uniq.sum()]
    snr = snr_u[np.cumsum(uniq) - 1]
    return idf, truth, snr, groups(f, z)


POSES = sorted(read_truth())


@pytest.mark.parametrize("pose", POSES)
def test_example_frf_pose_against_truth(pose):
    idf, truth, snr, grp = assess(pose)
    f, z = truth[:, 0], truth[:, 1]
    excited = np.zeros(len(f), bool)
    for g in grp:
        excited[g] = max(snr[g]) >= SNR_WEAK
    for k, fk in enumerate(idf.freq_hz):
        if fk > f.max() * 1.002:
            continue  # above the truth's six modes: not assessable
        r = int(np.argmin(np.abs(f - fk)))
        assert abs(fk / f[r] - 1) < 0.002, (pose, fk, f)
        if excited[r] or not idf.weak[k]:
            assert abs(idf.damping[k] / z[r] - 1) < 0.10, (pose, fk, idf.damping[k], z[r])
    for g in grp:
        if max(snr[g]) >= SNR_WEAK:
            assert any(np.min(np.abs(idf.freq_hz / f[r] - 1)) < 0.002 for r in g), (pose, f[g], idf.freq_hz)
