"""How much memory a model takes to build, assemble and solve, and whether this machine has it.

Estimates, from sizes alone (nothing is allocated to find them):

* the model and its assembly: each rod holds dense K and M over its node DOFs
  (k = 6 (nodes) of them), and the assembler sums each rod's dense k x k blocks
  through a sparsity pattern it builds once per model: about
  :data:`ASSEMBLY_BYTES_PER_ENTRY` bytes per entry of the rods' blocks at its peak
  (measured: 460 at t = 10, 20 and 40), so the first assembly grows as t^2 per rod;
* the dense eigen solve (LAPACK): K and M as dense arrays and LAPACK's working copies
  of both, ``4 n^2`` doubles for the lowest modes, ``6 n^2`` for all of them (measured
  4.0 and 6.0), and the vectors, with :data:`HEADROOM`;
* the sparse eigen solve (shift-invert ARPACK): about :data:`SPARSE_BYTES_PER_NONZERO`
  bytes per non-zero of K (the matrices, the shifted matrix and its LU factors;
  measured 37), and the Lanczos vectors, with :data:`HEADROOM`.

The memory available is the ``SRRR_PIN_MEMORY_LIMIT_BYTES`` environment variable when
it is set (bytes; for tests, or to keep a share of the machine for something else),
else ``MemAvailable`` of ``/proc/meminfo``; where neither is to be had, nothing is
refused.  Each phase is compared with it on its own (what the assembly takes for its
pattern is free again at the solve).  Needs below :data:`ALWAYS_FITS_BYTES` are never
refused and cost no look-up.
"""

from __future__ import annotations

import math
import os

from ..errors import MemoryLimitError, SrrrPinError

#: Environment variable: the memory available to srrr-pin (bytes), instead of MemAvailable.
MEMORY_LIMIT_ENV = "SRRR_PIN_MEMORY_LIMIT_BYTES"
#: Peak bytes of the first assembly per entry of the rods' dense k x k blocks (K and M together).
ASSEMBLY_BYTES_PER_ENTRY = 480
#: Bytes the model keeps per entry of a rod's blocks: K_local and M_local, and their stacked copy
#: in the assembly plan (4 doubles).
MODEL_BYTES_PER_ENTRY = 32
#: Bytes of the sparse shift-invert solve per non-zero of K.
SPARSE_BYTES_PER_NONZERO = 48
#: Doubles of the dense solve per n^2: for the lowest modes (LAPACK gvx) and for all of them (gvd).
DENSE_SUBSET_SQUARES = 4
DENSE_ALL_SQUARES = 6
#: Needs below this are never refused (and read no memory figure): 32 MiB (t = 10 needs 27 MB).
ALWAYS_FITS_BYTES = 32 * 2**20
#: Factor on the solvers' measured needs (the allocator, the arrays' headers, a library's version).
HEADROOM = 1.1


def available_memory() -> tuple:
    """The memory srrr-pin may take now.

    Returns
    -------
    (bytes, source) : (int or None, str)
        ``SRRR_PIN_MEMORY_LIMIT_BYTES`` when set, else ``MemAvailable`` of
        ``/proc/meminfo`` or, where less, what the address-space limit (``ulimit -v``) leaves this
        process; ``(None, 'unknown')`` where none can be read.

    Raises
    ------
    SrrrPinError
        The environment variable is not a non-negative number of bytes.
    """
    raw = os.environ.get(MEMORY_LIMIT_ENV, "").strip()
    if raw:
        try:
            value = float(raw)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= 0):
            raise SrrrPinError(f"{MEMORY_LIMIT_ENV}={raw!r}: must be a number of bytes >= 0")
        return int(value), MEMORY_LIMIT_ENV
    found, source = None, "unknown"
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    found, source = int(line.split()[1]) * 1024, "MemAvailable in /proc/meminfo"
                    break
    except (OSError, ValueError, IndexError):
        pass
    room = _address_space_left()
    if room is not None and (found is None or room < found):
        found, source = room, "the address-space limit (ulimit -v) less this process's size"
    return found, source


def _address_space_left() -> int | None:
    """Bytes the address-space limit (``ulimit -v``, RLIMIT_AS) leaves this process; None without a limit."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft == resource.RLIM_INFINITY:
            return None
        with open("/proc/self/status") as fh:
            size = next(int(line.split()[1]) * 1024 for line in fh if line.startswith("VmSize:"))
        return max(0, soft - size)
    except (ImportError, OSError, ValueError, StopIteration):
        return None


def rod_block_entries(rod_nodes) -> int:
    """Entries of the rods' dense blocks: the sum of k^2 over the rods, k = 6 (nodes of the rod).

    Parameters
    ----------
    rod_nodes : iterable of int
        Number of nodes of each rod.
    """
    return sum((6 * int(m)) ** 2 for m in rod_nodes)


def assembly_bytes(entries: int) -> int:
    """Peak bytes to build a model with ``entries`` rod-block entries and assemble its K and M once."""
    return (MODEL_BYTES_PER_ENTRY + ASSEMBLY_BYTES_PER_ENTRY) * int(entries)


def dense_solve_bytes(n: int, n_modes: int | None, vectors: bool = True) -> int:
    """Bytes of the dense LAPACK solve of an n x n pencil for the lowest ``n_modes`` (None: all)."""
    squares = DENSE_ALL_SQUARES if n_modes is None else DENSE_SUBSET_SQUARES
    kept = n if n_modes is None else n_modes
    return int(HEADROOM * 8 * n * (squares * n + (kept if vectors else 0) + 8))


def sparse_solve_bytes(nonzeros: int, n: int, computed: int) -> int:
    """Bytes of the sparse shift-invert solve: K with ``nonzeros`` non-zeros, ``computed`` modes computed.

    ``computed`` counts the modes wanted and the margin the solver adds
    (:func:`~srrr_pin.core.modal.margin_for`); ARPACK keeps 2 ``computed`` + 1 Lanczos vectors.
    """
    return int(HEADROOM * (SPARSE_BYTES_PER_NONZERO * int(nonzeros) + 8 * n * (3 * computed + 1)))


def format_bytes(b: float) -> str:
    """``1.23 GB``, ``45.6 MB`` (decimal units)."""
    return f"{b / 1e9:.3g} GB" if b >= 1e9 else f"{b / 1e6:.3g} MB"


def check_model_memory(n: int, rod_nodes, elements_per_rod: int, n_modes: int = 6, computed: int = 12) -> None:
    """Refuse, before anything is built, a model this machine cannot build, assemble and solve.

    The solve is counted with the sparse path (the least memory; ``'auto'`` takes it when the
    dense one would not fit, :func:`pick_solver`).

    Parameters
    ----------
    n : int
        Number of coordinates.
    rod_nodes : iterable of int
        Number of nodes of each rod.
    elements_per_rod : int
        For the message.
    n_modes, computed : int
        Modes the solve is sized for, and the modes the sparse solver computes for them
        (with its margin).

    Raises
    ------
    MemoryLimitError
        Naming the need of each phase and the memory available.
    """
    entries = rod_block_entries(rod_nodes)
    assemble = assembly_bytes(entries)
    solve = sparse_solve_bytes(entries, n, computed)
    if max(assemble, solve) <= ALWAYS_FITS_BYTES:
        return
    available, source = available_memory()
    if available is None or max(assemble, solve) <= available:
        return
    dense = dense_solve_bytes(n, n_modes)
    raise MemoryLimitError(
        f"elements_per_rod {elements_per_rod} ({n} coordinates) is more than this machine can take: building and "
        f"assembling K and M would need about {format_bytes(assemble)} (each rod's dense blocks grow as its "
        f"elements squared) and the eigen solve about {format_bytes(solve)} (sparse; dense {format_bytes(dense)}); "
        f"{format_bytes(available)} available ({source}); use fewer elements per rod",
        need=max(assemble, solve), available=available)


#: Peak bytes of ``srrr-pin frf`` per frequency line and channel: the FRF (complex), the modal superposition
#: and the written CSV or UFF 58 and Bode plot.  Measured: 89 B (33 channels, 2e5 and 1e6 lines, the same
#: for CSV and UFF; 175 MB at 1581 lines are the package and the model).
FRF_BYTES_PER_CHANNEL_LINE = 100


def check_frf_memory(lines: int, channels: int) -> None:
    """Refuse, before the solve, FRFs of ``lines`` lines at ``channels`` channels that would not fit.

    Raises
    ------
    MemoryLimitError
        Naming the need, the memory available and the most lines that fit.
    """
    need = int(HEADROOM * FRF_BYTES_PER_CHANNEL_LINE * lines * channels)
    if need <= ALWAYS_FITS_BYTES:
        return
    available, source = available_memory()
    if available is None or need <= available:
        return
    fits = int(available / (HEADROOM * FRF_BYTES_PER_CHANNEL_LINE * channels))
    raise MemoryLimitError(f"--lines {lines}: {channels} channels x {lines} lines would need about "
                           f"{format_bytes(need)} (the FRFs and their file and plot), and {format_bytes(available)} "
                           f"are available ({source}); at most {fits} lines fit", need=need, available=available)


def pick_solver(requested: str, n: int, n_modes: int | None, vectors: bool, nonzeros, dense_limit: int,
                sparse_modes: int | None = None, available: int | None = None) -> str:
    """The eigen solver to use, given the memory: ``'dense'`` or ``'sparse'``.

    ``'auto'`` takes the dense solver up to ``dense_limit`` coordinates when it fits, else the
    sparse one when that fits; a solver asked for by name is checked.

    Parameters
    ----------
    requested : {'auto', 'dense', 'sparse'}
    n : int
    n_modes : int or None
        None: every mode (the dense solver only).
    vectors : bool
    nonzeros : callable
        ``nonzeros() -> int``, the non-zeros of K (called only when the sparse need matters).
    dense_limit : int
        Coordinates up to which ``'auto'`` prefers the dense solver.
    sparse_modes : int, optional
        Modes the sparse solver computes for ``n_modes`` (with its margin; default ``n_modes``).
    available : int, optional
        Bytes available (default :func:`available_memory`).

    Raises
    ------
    MemoryLimitError
        No allowed solver fits.
    """
    if n_modes is None and requested == "sparse":
        return "sparse"  # which refuses: it finds the lowest modes only
    if requested == "auto":
        options = ["dense"] if n_modes is None else (["dense", "sparse"] if n <= dense_limit else ["sparse"])
    else:
        options = [requested]
    dense = dense_solve_bytes(n, n_modes, vectors)
    if options[0] == "dense" and dense <= ALWAYS_FITS_BYTES:
        return "dense"
    needs = {"dense": dense}
    if "sparse" in options:
        needs["sparse"] = sparse_solve_bytes(nonzeros(), n, sparse_modes or n_modes)
        if options[0] == "sparse" and needs["sparse"] <= ALWAYS_FITS_BYTES:
            return "sparse"
    source = "given"
    if available is None:
        available, source = available_memory()
    if available is None:
        return options[0]
    for option in options:
        if needs[option] <= available:
            return option
    what = ", ".join(f"{format_bytes(needs[o])} ({o})" for o in options)
    raise MemoryLimitError(f"the eigen solve of {n} coordinates would need {what}; {format_bytes(available)} "
                           f"available ({source}); use fewer elements per rod", need=min(needs[o] for o in options),
                           available=available)
