"""Physical priors: what is plausible for this robot, beside what is physical at all.

Every parameter of a family has bounds (:class:`~srrr_pin.core.effects.Strength`: what is
physical at all, and what the search may reach); some have a prior as well (``prior_sd``: a
normal prior on the internal value, the log of a factor, about its neutral value).  A fit is
then MAP: its residuals gain one row per such parameter, ``(z - z_neutral) / sd`` in the same
units as the noise-weighted data.  A fit that needs a value beyond :data:`PLAUSIBLE_SD` prior
standard deviations is *implausible* (an aluminium tube 22 % softer than its datasheet, or 50 %
denser): it is reported, and never selected as the explanation.
"""

from __future__ import annotations

import numpy as np

#: A fitted value more than this many prior standard deviations from its neutral value is implausible
#: (a normal prior's two-sided p = 6e-5).
PLAUSIBLE_SD = 4.0


def prior_rows(spec, z) -> np.ndarray:
    """The prior's residual rows at ``z``: ``(z_i - z_neutral_i) / sd_i`` of the parameters that have a prior.

    Parameters
    ----------
    spec : Spec
    z : ndarray, shape (n,)
        Internal values (log for log-parameters).

    Returns
    -------
    ndarray, shape (n_prior,)
    """
    return np.array([(zi - p.to_z(p.neutral)) / p.prior_sd for p, zi in zip(spec.params, z)
                     if p.prior_sd is not None])


def prior_jacobian(spec) -> np.ndarray:
    """d prior_rows / dz, shape (n_prior, n): one row per parameter with a prior, ``1 / sd`` on its column."""
    n = len(spec.params)
    rows = [np.eye(1, n, i)[0] / p.prior_sd for i, p in enumerate(spec.params) if p.prior_sd is not None]
    return np.array(rows).reshape(len(rows), n)


def implausible(spec, x) -> list:
    """The parameters of ``spec`` whose values ``x`` lie beyond :data:`PLAUSIBLE_SD` prior standard deviations.

    Returns
    -------
    list of str
        ``'<candidate>: <key> = <value> (<k> prior sd from <neutral>)'``.
    """
    out, i = [], 0
    for c in spec.candidates:
        for p in c.params:
            if p.prior_sd is not None:
                k = abs(p.to_z(x[i]) - p.to_z(p.neutral)) / p.prior_sd
                if k > PLAUSIBLE_SD:
                    out.append(f"{c.name}: {p.key} = {x[i]:.4g} ({k:.1f} prior sd from {p.neutral:g})")
            i += 1
    return out


def priors_table(library) -> list:
    """The priors of the candidates' families, as summary.json states them: one dict per family parameter."""
    out, seen = [], set()
    for c in library:
        for p in c.params:
            key = (c.family, p.key, p.index)
            if key in seen:
                continue
            seen.add(key)
            out.append({"family": c.family, "parameter": p.key if p.index is None else f"{p.key}[{p.index}]",
                        "bounds": [p.lower, p.upper], "scale": "log" if p.log else "linear",
                        "prior": ("uniform within the bounds" if p.prior_sd is None else
                                  f"log-normal about {p.neutral:g}, sd {p.prior_sd:g} of the log"),
                        "plausible": (None if p.prior_sd is None else
                                      [p.to_x(p.to_z(p.neutral) - PLAUSIBLE_SD * p.prior_sd),
                                       p.to_x(p.to_z(p.neutral) + PLAUSIBLE_SD * p.prior_sd)])})
    return out
