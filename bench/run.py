"""Benchmark (not a timed test): ``python bench/run.py`` (``make bench``), about five minutes.

Everything in ONE run on this machine, per pose over the paper1 Fig. 8 grid (o on
z = 0.35 m, x, y in -0.1:0.1:0.01, feet of paper1: 441 poses), t = 10:

(a)  OpenSeesPy build + eigen, built the way a user would for speed: the same beam
     model (ElasticTimoshenkoBeam -cMass, rigid platform links from o, feet pinned)
     with the ``Penalty`` constraint handler (1e14), eight modes asked of ARPACK and
     the platform mass and inertia as one nodal mass at o (exact here: the platform
     is not rotated on this grid);
(a0) our reference builder as the tests use it (``fe_reference`` defaults:
     ``Transformation`` handler, n + 6 modes, inertia as linked point masses), on a
     subset of the grid, with the breakdown of what makes it slow;
(b)  our exact sparse solution: set_pose + assemble + shift-invert (and the dense
     LAPACK one that ``compute_modes`` uses below 1500 coordinates, on a subset);
(c)  the fast path of ``srrr-pin map`` (``compute_map``: condensation, warm-started
     subspace iteration, residual correction);
(h)  the hybrid robot (the 4SRRR with the UR5 on its platform, docs/hybrid.md): the fast
     path of its map against an OpenSeesPy model of the hybrid
     (``references/opensees_hybrid.py``, built as (a)) per pose, with the largest f1-f6
     deviation of both from our exact hybrid solution.

It prints ms per pose (wall and CPU of this process), the ratios, the largest
f1-f6 deviation of (c) from (a) and (b) (and, on the paper2 grid with its
repeated pair, from the exact solution), peak memory, the whole-process time of
``srrr-pin map`` for 441 poses minus that for one pose divided by 440, and the
speed-up of a Dask sweep with two workers.  ``--parts`` runs a subset (e.g.
``--parts hybrid``; the ratios of a part are always measured within it).  BLAS runs single-threaded
(``OPENBLAS_NUM_THREADS=1`` unless set otherwise), as OpenSees' reference BLAS does.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402

import numpy as np  # noqa: E402

from srrr_pin import build_model, named_pose, set_pose  # noqa: E402
from srrr_pin.core.assembly import assemble  # noqa: E402
from srrr_pin.core.modal import frequencies_hz, solve_eigen  # noqa: E402
from srrr_pin.references.opensees import reference_modes  # noqa: E402
from srrr_pin.studies.workspace import DEFAULT_Z, compute_map, grid_poses, parse_range  # noqa: E402

#: The user's OpenSees model: Penalty handler, 6 + 2 modes asked, nodal platform mass.
COMPETENT = dict(constraints="Penalty", margin=2, platform_mass="nodal")
#: What changes in the breakdown of the reference builder's time.
BREAKDOWN = (
    ("fe_reference default (Transformation, 12 modes, point masses)", {}),
    ("  ... 6 + 2 modes instead of 12", dict(margin=2)),
    ("  ... nodal platform mass instead of point masses", dict(platform_mass="nodal")),
    ("  ... Penalty 1e14 instead of Transformation", dict(constraints="Penalty")),
    ("  ... Penalty + 6 modes exactly (no margin)", dict(constraints="Penalty", margin=0, platform_mass="nodal")),
    ("  ... Penalty + 6 + 2 modes + nodal mass = (a)", COMPETENT),
)


class Clock:
    """Wall and CPU time of a block, per item."""

    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.wall
        self.cpu = time.process_time() - self.cpu

    def per(self, n):
        return 1e3 * self.wall / n, 1e3 * self.cpu / n


def grid(pose="paper1", step=0.01):
    xs = parse_range(f"-0.1:0.1:{step}")
    return grid_poses(named_pose(pose), xs, xs, DEFAULT_Z[pose])


def opensees(model, poses, **options):
    data = model.createData()
    out = []
    for pose in poses:
        set_pose(model, data, pose)  # geometry only; OpenSees builds and solves its own model
        out.append(reference_modes(model, data, 6, shapes=False, **options).freq_hz)
    return np.array(out)


def exact(model, poses, method):
    data = model.createData()
    out = []
    for pose in poses:
        set_pose(model, data, pose)
        K, M = assemble(model, data)
        out.append(frequencies_hz(solve_eigen(K, M, 6, method)[0]))
    return np.array(out)


def dev(a, b):
    return float(np.abs(np.asarray(a) / np.asarray(b) - 1).max())


def map_process(out_dir, xy_range):
    """Whole-process wall time of ``srrr-pin map --pose paper1`` (the console script's code) and its exit."""
    cmd = [sys.executable, "-m", "srrr_pin.cli", "map", "--pose", "paper1", "--out", out_dir,
           f"--xy-range={xy_range}"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr}")
    return seconds


def _spin(n):
    s = 0
    for i in range(n):
        s += i * i
    return s


def parallel_control(n=4_000_000):
    """Speed-up of two plain Python processes on this machine now (what two Dask workers can get at most)."""
    import multiprocessing as mp

    t0 = time.perf_counter()
    _spin(n)
    _spin(n)
    serial = time.perf_counter() - t0
    with mp.get_context("spawn").Pool(2) as pool:
        pool.map(_spin, [1000, 1000])  # started
        t0 = time.perf_counter()
        pool.map(_spin, [n, n])
        parallel = time.perf_counter() - t0
    return serial / parallel


def pool_control(designs, settings) -> tuple:
    """The sweep's designs on a plain pool of two processes, no Dask: (serial s, pool s), the same tasks."""
    import multiprocessing as mp

    from srrr_pin.studies.sweep import run_design, warm_up

    t0 = time.perf_counter()
    for d in designs:
        run_design(d, settings)
    serial = time.perf_counter() - t0
    with mp.get_context("spawn").Pool(2) as pool:
        pool.starmap(warm_up, [(), ()])
        pool.starmap(run_design, [(designs[0], settings)] * 2)  # first calls on both processes
        t0 = time.perf_counter()
        pool.starmap(run_design, [(d, settings) for d in designs], chunksize=1)
        parallel = time.perf_counter() - t0
    return serial, parallel


def hybrid(poses, step):
    """(h): the hybrid robot's map fast path against the OpenSees hybrid, per pose, in this run."""
    import warnings

    from srrr_pin.arm import ArmSpec
    from srrr_pin.references.opensees_hybrid import reference_hybrid_modes

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the UR5's stated inertias (ImplausibleInertiaWarning)
        model = build_model(elements_per_rod=10, arm=ArmSpec("ur5"))
    n = len(poses)
    data = model.createData()
    f_os = []
    with Clock() as c_os:
        for pose in poses:
            set_pose(model, data, pose)  # geometry only; OpenSees builds and solves its own hybrid
            f_os.append(reference_hybrid_modes(model, data, 6, **COMPETENT).freq_hz[:6])
    with Clock() as c_fast:
        f_fast = compute_map(model, "paper1", parse_range(f"-0.1:0.1:{step}"), None, 0.35).freq_hz.reshape(n, -1)
    with Clock() as c_exact:
        f_exact = exact(model, poses, "sparse")
    os_ms, fast_ms, exact_ms = c_os.per(n), c_fast.per(n), c_exact.per(n)
    print(f"\nhybrid robot (4SRRR + UR5 at its stated q, t = 10, {model.n_dof} coordinates), {n} poses of the grid")
    print(f"  (h-a) OpenSeesPy hybrid build + eigen (as (a)):         {os_ms[0]:8.2f} ms wall {os_ms[1]:8.2f} ms CPU")
    print(f"  (h-b) srrr-pin exact (set_pose + assemble + shift-invert): {exact_ms[0]:8.2f} ms wall "
          f"{exact_ms[1]:8.2f} ms CPU")
    print(f"  (h-c) srrr-pin map fast path:                          {fast_ms[0]:8.2f} ms wall "
          f"{fast_ms[1]:8.2f} ms CPU")
    print(f"  fast path vs OpenSees hybrid: {os_ms[0] / fast_ms[0]:.1f}x wall, {os_ms[1] / fast_ms[1]:.1f}x CPU "
          "(goal 20x)")
    print(f"  largest |f / f_exact - 1| over f1-f6: fast path {dev(f_fast, f_exact):.1e}, OpenSees hybrid "
          f"{dev(f_os, f_exact):.1e} (goal 0.1 %)")


def floor(model, poses, a_ms):
    """Where the fast path's time per pose goes, stage by stage, against the floor of its method: one dense
    generalized eigen solution of the condensed (K, M) per pose (66 coordinates)."""
    from scipy.linalg import eigh

    from srrr_pin.core.assembly import assemble_matrices
    from srrr_pin.core.model import pose_geometries
    from srrr_pin.studies.fastpath import FastSolver, corrected_eigenvalues

    n = len(poses)
    with Clock() as c_setup:
        fast = FastSolver(model, 6)
    reduced, data = fast.reduced, fast.data
    with Clock() as c_geo:
        geometries = [pose_geometries(reduced, data, poses[i:i + 128]) for i in range(0, n, 128)]
    with Clock() as c_asm:  # per chunk, as the fast path does (no copy into one array)
        chunks = [assemble_matrices(reduced, data, ("K", "M", "H"), dense=True, geometry=g) for g in geometries]
    pencils = [(A[i, 0], A[i, 1]) for A in chunks for i in range(A.shape[0])]
    W, X = np.empty((n, fast.q)), np.empty((n, reduced.n_dof, fast.q))
    with Clock() as c_eig:
        for i, (K, M) in enumerate(pencils):
            W[i], X[i] = fast.ritz_pairs(K, M)
    with Clock() as c_cor:
        start = 0
        for A in chunks:
            corrected_eigenvalues(W[start:start + len(A)], X[start:start + len(A)], A[:, 2], 6)
            start += len(A)
    with Clock() as c_dense:
        for K, M in pencils:
            eigh(K, M, driver="gvd")
    with Clock() as c_low:
        for K, M in pencils:
            eigh(K, M, subset_by_index=[0, fast.q - 1], driver="gvx")
    stages = (("inverse kinematics and geometry (pose_geometries, batches of 128)", c_geo),
              ("assembly of the condensed K, M, H (assemble_matrices, dense)", c_asm),
              ("eigen: warm-started subspace iteration", c_eig),
              ("residual correction", c_cor))
    total = sum(c.cpu for _, c in stages)
    print(f"\nwhere the fast path's time goes ({n} poses, {reduced.n_dof} condensed coordinates; CPU ms per pose; "
          f"condensation once per model: {1e3 * c_setup.cpu:.0f} ms)")
    for label, c in stages:
        print(f"  {label:70s}{c.per(n)[1]:8.3f} ms  {100 * c.cpu / total:4.0f} %")
    print(f"  {'sum of the stages':70s}{1e3 * total / n:8.3f} ms  = {a_ms[1] / (1e3 * total / n):.1f}x (a) CPU")
    print(f"  floor: dense generalized eigen of the {reduced.n_dof}-coordinate (K, M), every mode (gvd) "
          f"{c_dense.per(n)[1]:.3f} ms, the lowest {fast.q} (gvx) {c_low.per(n)[1]:.3f} ms per pose; "
          f"100x (a) would be {a_ms[1] / 100:.3f} ms")


def sweep_spec(designs, step=0.01):
    diameters = np.linspace(0.060, 0.080, designs)
    return {"base": {"elements_per_rod": 10},
            "designs": [{"name": f"D={d:.4f}", "parameters": {"rod_outer_diameter": float(d),
                                                              "rod_inner_diameter": float(d - 0.016)}}
                        for d in diameters],
            "grid": {"pose": "paper1", "xy_range": f"-0.1:0.1:{step}"}}


#: The parts of the benchmark, in the order they run.
PARTS = ("process", "core", "breakdown", "floor", "sweep", "hybrid", "identification")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--subset", type=int, default=7, help="every N-th grid pose for the slow variants (default 7)")
    ap.add_argument("--designs", type=int, default=8, help="designs of the Dask sweep (default 8)")
    ap.add_argument("--sweep-step", type=float, default=0.01,
                    help="grid step of the Dask sweep's designs (m, default 0.01: 441 poses; 0.005: 1681)")
    ap.add_argument("--quick", action="store_true", help="a coarse 5 x 5 grid instead of 21 x 21 (smoke test)")
    ap.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS),
                    help="what to run (default all): core = (a), (a0), (b), (b'), (c) and accuracy; process = the "
                         "whole srrr-pin map process; breakdown = why fe_reference is slow; identification = "
                         "bench/identification.py (seconds per pose of 33 FRFs); floor = where the fast "
                         "path's time per pose goes, against a 66-coordinate dense eigen solution; sweep = Dask; "
                         "hybrid = (h)")
    args = ap.parse_args()

    from importlib.metadata import version

    step = 0.05 if args.quick else 0.01
    poses = grid("paper1", step)
    n = len(poses)
    subset = poses[::args.subset]
    model = build_model(elements_per_rod=10)
    print(f"machine: {os.cpu_count()} cores, {platform.machine()} {platform.system()}, python "
          f"{platform.python_version()}, numpy {np.__version__}, OpenSeesPy {version('openseespy')}, "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, load average "
          f"{', '.join(f'{v:.1f}' for v in os.getloadavg())}")
    print(f"grid: paper1 Fig. 8, {n} poses (z = 0.35 m, x, y in -0.1:0.1:{step}), t = 10, {model.n_dof} coordinates")

    parts = set(args.parts)
    if "process" in parts:
        # whole-process time of the map command first (a fresh process each; before this one grows)
        with tempfile.TemporaryDirectory() as tmp:
            one = min(map_process(f"{tmp}/one", "0:0:0.01") for _ in range(2))
            full = min(map_process(f"{tmp}/full", f"-0.1:0.1:{step}") for _ in range(2))
        map_rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024

    if "core" in parts:
        rows = []
        with Clock() as c:
            f_a = opensees(model, poses, **COMPETENT)
        rows.append(("(a)  OpenSeesPy build + eigen, as a user would (Penalty, 6+2 modes, nodal mass)", n, c.per(n)))
        a_ms = c.per(n)
        with Clock() as c:
            f_a0 = opensees(model, subset)
        rows.append((f"(a0) OpenSeesPy, fe_reference defaults ({len(subset)} poses)", len(subset), c.per(len(subset))))
        with Clock() as c:
            f_b = exact(model, poses, "sparse")
        rows.append(("(b)  srrr-pin exact: set_pose + assemble + shift-invert", n, c.per(n)))
        with Clock() as c:
            f_bd = exact(model, subset, "dense")
        rows.append((f"(b') srrr-pin exact, dense LAPACK ({len(subset)} poses)", len(subset), c.per(len(subset))))
        with Clock() as c:
            wmap = compute_map(model, "paper1", parse_range(f"-0.1:0.1:{step}"), None, 0.35)
        f_c = wmap.freq_hz.reshape(n, -1)
        rows.append(("(c)  srrr-pin fast path (srrr-pin map: condensation, IK, solution)", n, c.per(n)))
        tracemalloc.start()
        compute_map(model, "paper1", parse_range(f"-0.1:0.1:{step}"), None, 0.35)
        traced = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()

        print(f"\n{'':86s}{'wall ms':>9s}{'CPU ms':>9s}{'(a)/x wall':>12s}{'(a)/x CPU':>11s}")
        for label, _, (wall, cpu) in rows:
            print(f"{label:86s}{wall:9.2f}{cpu:9.2f}{a_ms[0] / wall:11.1f}x{a_ms[1] / cpu:10.1f}x")
        print(f"fast path vs exact sparse: {rows[2][2][0] / rows[-1][2][0]:.1f}x wall, "
              f"{rows[2][2][1] / rows[-1][2][1]:.1f}x CPU")

        print("\naccuracy, largest |f / f_ref - 1| over f1-f6 of every pose")
        print(f"  (c) fast vs (b) exact:         {dev(f_c, f_b):.2e}")
        print(f"  (c) fast vs (a) OpenSeesPy:    {dev(f_c, f_a):.2e}")
        print(f"  (b) exact vs (a) OpenSeesPy:   {dev(f_b, f_a):.2e}")
        print(f"  (b) exact vs (a0) fe_reference: {dev(f_b[::args.subset], f_a0):.2e}")
        print(f"  (b) sparse vs (b') dense:      {dev(f_b[::args.subset], f_bd):.2e}")
        centre = n // 2
        print(f"  paper1 centre f6/f5 - 1: exact {f_b[centre, 5] / f_b[centre, 4] - 1:.1e}, "
              f"fast {f_c[centre, 5] / f_c[centre, 4] - 1:.1e}")
        p2 = grid("paper2", step)
        f_b2 = exact(model, p2, "sparse")
        f_c2 = compute_map(model, "paper2", parse_range(f"-0.1:0.1:{step}"), None, DEFAULT_Z["paper2"]).freq_hz
        f_c2 = f_c2.reshape(len(p2), -1)
        print(f"  paper2 grid, (c) fast vs (b) exact: {dev(f_c2, f_b2):.2e}; centre f2/f1 - 1: exact "
              f"{f_b2[centre, 1] / f_b2[centre, 0] - 1:.1e}, fast {f_c2[centre, 1] / f_c2[centre, 0] - 1:.1e}")

    else:  # what the other parts compare with: (a) and the exact solution on the subset
        with Clock() as c:
            opensees(model, subset, **COMPETENT)
        a_ms = c.per(len(subset))
        f_b = np.full((n, 6), np.nan)
        f_b[::args.subset] = exact(model, subset, "sparse")
    if "process" in parts:
        print("\nmemory")
        print(f"  peak RSS of the srrr-pin map process ({n} poses): {map_rss:.0f} MB")
        print("\nwhole process, srrr-pin map --pose paper1 (a fresh python each, pictures included)")
        print(f"  {n} poses: {full:.2f} s; 1 pose: {one:.2f} s; (full - one) / {n - 1} = "
              f"{1e3 * (full - one) / (n - 1):.2f} ms/pose ({a_ms[0] / (1e3 * (full - one) / (n - 1)):.1f}x (a) wall)")

    if "core" in parts:
        print(f"  peak traced allocations of the fast map in this process: {traced:.1f} MB")
    if "breakdown" in parts:
        print("\nwhy fe_reference's default is slow (OpenSeesPy, " f"{len(subset)} poses)")
        base = None
        for label, options in BREAKDOWN:
            with Clock() as c:
                f = opensees(model, subset, **options)
            wall = c.per(len(subset))[0]
            base = base or wall
            print(f"  {label:66s}{wall:9.2f} ms/pose {base / wall:6.1f}x   "
                  f"dev vs exact {dev(f, f_b[::args.subset]):.1e}")

    if "floor" in parts:
        floor(model, poses, a_ms)
    if "sweep" in parts:
        from srrr_pin.studies.sweep import run_sweep

        spec = sweep_spec(2 if args.quick else args.designs, step if args.quick else args.sweep_step)
        serial = run_sweep(spec, "serial")
        t0 = time.perf_counter()
        parallel = run_sweep(spec, workers=2)
        total = time.perf_counter() - t0
        same = all(np.array_equal(a["freq_hz"], b["freq_hz"]) for a, b in zip(serial.results, parallel.results))
        control = parallel_control()
        from srrr_pin.studies.sweep import expand

        designs, settings = expand(spec, "bench")
        pool_serial, pool_parallel = pool_control(designs, settings)
        print(f"\nDask sweep: {len(serial.designs)} designs (rod diameters) x {len(serial.results[0]['poses'])} "
              f"poses, fast path; one task per design, {serial.seconds / len(serial.designs):.2f} s each serially")
        print(f"  serial {serial.seconds:.2f} s; LocalCluster of 2 worker processes {parallel.seconds:.2f} s "
              f"(+ {total - parallel.seconds:.2f} s to start it, import on the workers and stop it): speed-up "
              f"{serial.seconds / parallel.seconds:.2f}x ({serial.seconds / total:.2f}x with the start); "
              f"results identical: {same}")
        print(f"  control: two plain Python processes run {control:.2f}x faster than one after the other on this "
              f"machine right now (load average {', '.join(f'{v:.1f}' for v in os.getloadavg())}); the same "
              f"designs on a plain pool of two processes (no Dask): {pool_serial:.2f} s serial, {pool_parallel:.2f} s "
              f"on the pool, {pool_serial / pool_parallel:.2f}x")
    if "hybrid" in parts:
        hybrid(poses, step)
    if "identification" in parts:
        import runpy

        print("\nidentification from FRFs (bench/identification.py, the bundled hammer test, no pictures)")
        here = os.path.dirname(os.path.abspath(__file__))
        runpy.run_path(os.path.join(here, "identification.py"))["main"](["--no-pictures"] + (["--poses", "2"]
                                                                                              if args.quick else []))
    print(f"\npeak RSS of this benchmark process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
