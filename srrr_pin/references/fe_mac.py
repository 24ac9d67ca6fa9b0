"""Our mode shapes against the independent OpenSees reference: MAC matrices (paper Fig. 7).

The shapes compared are the nodal translations (m, world axes) at every FE node
of the OpenSees model (each node once: the rod nodes, the joints and the feet,
and o), ours interpolated there with the beam shape functions
(:func:`srrr_pin.core.interpolation.rod_displacements`).  Distinct modes are compared
one to one (:func:`srrr_pin.correlation.mac.MAC`); modes of a repeated frequency
(paper1 f5 = f6, paper2 f1 = f2 and f6 = f7) have an arbitrary basis in either
code and are compared as subspaces (:func:`srrr_pin.correlation.mac.subspace_mac`).
When the last requested mode belongs to a repeated group, the comparison is
extended to the whole group (paper2: 7 modes for the first six).

Requires ``openseespy``; the plot requires matplotlib.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..correlation.mac import MAC, repeated_groups, subspace_mac
from ..errors import SrrrPinError


@dataclass(frozen=True)
class FeMac:
    """MAC of our modes against OpenSees' at one pose.

    Attributes
    ----------
    pose : str
    freq_hz : ndarray, shape (n,)
        Ours (Hz).
    ref_freq_hz : ndarray, shape (n,)
        OpenSees' (Hz).
    mac : ndarray, shape (n, n)
        ``MAC(ours, theirs)``: rows ours, columns OpenSees.
    groups : list of tuple of int
        0-based indices of modes with equal frequencies (ours), singletons included.
    subspace : dict
        ``group -> cos^2 of the principal angles`` between our and OpenSees'
        shapes of the group (a 1-element array for a distinct mode: its MAC).
    n_compared : int
        Number of DOFs compared (3 translations per node).
    n_requested : int
        Modes asked for; ``n`` may be larger to complete a repeated group.
    """

    pose: str
    freq_hz: np.ndarray
    ref_freq_hz: np.ndarray
    mac: np.ndarray
    groups: list
    subspace: dict
    n_compared: int
    n_requested: int

    @property
    def distinct(self) -> list:
        """0-based indices of the modes with a frequency of their own."""
        return [g[0] for g in self.groups if len(g) == 1]

    @property
    def repeated(self) -> list:
        """The groups of two or more modes with one frequency."""
        return [g for g in self.groups if len(g) > 1]


def nodal_translations(model, data, ref) -> tuple:
    """Our shapes and OpenSees' at the reference's nodes, lined up.

    Parameters
    ----------
    model, data : Model, Data
        ``data.modes`` holds our modes (n_dof, n).
    ref : ReferenceResult
        :func:`srrr_pin.references.opensees.reference_modes` with ``shapes=True``.

    Returns
    -------
    ours, theirs : ndarray, shape (3 p, n) and (3 p, n_ref)
        Translations at the p distinct nodes (m per unit modal coordinate).
    """
    from ..core.interpolation import platform_displacements, rod_displacements

    if not ref.shapes:
        raise SrrrPinError("the reference has no shapes: call reference_modes(..., shapes=True)")
    seen, ours, theirs = set(), [], []
    tag = ref.node_tags[("o",)]
    seen.add(tag)
    ours.append(platform_displacements(model, data, data.modes, [(0.0, 0.0, 0.0)])[0])  # (3, n)
    theirs.append(ref.shapes[tag][:, :3].T)
    for (limb, rod), r in model.rods.items():
        keep = [k for k in range(len(r.nodes_s)) if ref.node_tags[(limb, rod, k)] not in seen]
        seen.update(ref.node_tags[(limb, rod, k)] for k in keep)
        disp = rod_displacements(model, data, data.modes, limb, rod, r.nodes_s[keep])[:, :3]  # (q, 3, n)
        ours.extend(disp)
        theirs.extend(ref.shapes[ref.node_tags[(limb, rod, k)]][:, :3].T for k in keep)
    return np.vstack(ours), np.vstack(theirs)


def fe_mac(model, data, n_modes: int = 6, rtol: float = 1e-6) -> FeMac:
    """MAC of our first ``n_modes`` (completed to a whole repeated group) against OpenSees' at the pose in ``data``.

    Parameters
    ----------
    model, data : Model, Data
        A pose set in ``data``; ``model`` with the consistent mass (as the reference).
    n_modes : int
    rtol : float
        Relative tolerance for equal frequencies (:func:`~srrr_pin.correlation.mac.repeated_groups`).
    """
    from ..core.modal import compute_modes, margin_for
    from .opensees import reference_modes

    if data.geometry is None:
        raise SrrrPinError("set a pose first (set_pose)")
    if not 1 <= n_modes <= model.n_dof:
        raise SrrrPinError(f"n_modes must lie in 1..{model.n_dof}, got {n_modes}")
    extra = min(model.n_dof, n_modes + margin_for(n_modes))
    f_all, _ = compute_modes(model, data, extra)
    groups = [g for g in repeated_groups(f_all, rtol) if g[0] < n_modes]
    n = groups[-1][-1] + 1
    if n == extra and extra < model.n_dof:  # a group may go on past what we computed
        raise SrrrPinError(f"more than {extra - n_modes} modes repeat the frequency of mode {n_modes}")
    compute_modes(model, data, n)
    ref = reference_modes(model, data, n, shapes=True)
    ours, theirs = nodal_translations(model, data, ref)
    mac = MAC(ours, theirs)
    subspace = {g: subspace_mac(ours[:, list(g)], theirs[:, list(g)]) for g in groups}
    return FeMac(data.pose.name, data.freq_hz.copy(), np.asarray(ref.freq_hz), mac, groups, subspace,
                 ours.shape[0], n_modes)


def format_fe_mac(result: FeMac) -> str:
    """Text of a :class:`FeMac`: frequencies, the MAC matrix and the subspace values."""
    n = len(result.freq_hz)
    lines = [f"== {result.pose}: MAC of srrr-pin (rows) vs OpenSeesPy (columns), "
             f"{result.n_compared} nodal translations =="]
    lines.append(f"{'':>22s}" + "".join(f"{'OS ' + str(j + 1):>8s}" for j in range(n)))
    for i in range(n):
        lines.append(f"{'mode ' + str(i + 1):>8s} {result.freq_hz[i]:9.3f} Hz " +
                     "".join(f"{v:8.4f}" for v in result.mac[i]))
    lines.append("OpenSees (Hz)         " + "".join(f"{v:8.2f}" for v in result.ref_freq_hz))
    for g in result.groups:
        label = "+".join(str(k + 1) for k in g)
        values = ", ".join(f"{1.0 - v:.1e}" for v in result.subspace[g])
        kind = "subspace: 1 - cos^2 of the principal angles" if len(g) > 1 else "1 - MAC"
        lines.append(f"  mode {label:>5s} ({result.freq_hz[g[0]]:8.3f} Hz): {kind} = {values}")
    return "\n".join(lines)


def plot_fe_mac(result: FeMac, ax=None):
    """The MAC matrix as an annotated picture (paper Fig. 7), repeated groups framed.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    if ax is None:
        _, ax = plt.subplots(figsize=(4.8, 4.4), layout="constrained")
    n = len(result.freq_hz)
    image = ax.imshow(result.mac, vmin=0.0, vmax=1.0, cmap="viridis", origin="upper")
    for i in range(n):
        for j in range(n):
            v = result.mac[i, j]
            ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7, color="k" if v > 0.6 else "w")
    notes = []
    for g in result.repeated:
        a, b = g[0], g[-1]
        ax.add_patch(Rectangle((a - 0.5, a - 0.5), b - a + 1, b - a + 1, fill=False, ec="r", lw=2))
        notes.append(f"{'+'.join(str(k + 1) for k in g)}: {result.subspace[g].min():.6f}")
    ticks = range(n)
    ax.set_xticks(ticks, [f"{j + 1}\n{result.ref_freq_hz[j]:.1f}" for j in ticks], fontsize=7)
    ax.set_yticks(ticks, [f"{i + 1}: {result.freq_hz[i]:.1f}" for i in ticks], fontsize=7)
    ax.set_xlabel("OpenSeesPy mode (Hz)")
    ax.set_ylabel("srrr-pin mode (Hz)")
    title = f"{result.pose}: MAC"
    if notes:
        title += "\nrepeated (red), subspace cos$^2$ min: " + ", ".join(notes)
    ax.set_title(title, fontsize=9)
    ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.04)
    return ax


def fig7(results, path=None):
    """One MAC picture per pose side by side; saved to ``path`` (PNG) when given.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    results = list(results)
    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 4.6), squeeze=False, layout="constrained")
    for ax, r in zip(axes[0], results):
        plot_fe_mac(r, ax)
    fig.suptitle("Mode shapes of srrr-pin vs the independent OpenSeesPy model (paper Fig. 7)", fontsize=10)
    if path is not None:
        from ..io.outputs import atomic_file

        with atomic_file(path) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
    return fig
