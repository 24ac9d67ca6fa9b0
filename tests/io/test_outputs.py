"""Results written whole or not at all; a bad --out found before the work; Ctrl-C ends cleanly."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from srrr_pin import SrrrPinError
from srrr_pin.cli import main
from srrr_pin.io.outputs import atomic_folder, check_output_folder

DATA = Path(__file__).resolve().parents[2] / "srrr_pin" / "data"


def test_a_bad_output_folder_is_found_before_the_work(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out, message in ((afile, "exists and is not a folder"), (Path("/proc/srrr-pin-out"), "cannot write in /proc"),
                         (afile / "sub", "is not a folder")):
        with pytest.raises(SrrrPinError, match=message):
            check_output_folder(out, ("*.json",))
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "model.json").write_text("{}")  # the command's file name, in a folder it did not write
    with pytest.raises(SrrrPinError, match=r"is a folder srrr-pin did not write \(it has no \.srrr-pin-result"):
        check_output_folder(tmp_path / "mine", ("model.json", "*.png"))
    assert check_output_folder(tmp_path / "mine", ("model.json",), force=True) == tmp_path / "mine"
    with atomic_folder(tmp_path / "result") as tmp:  # a former result, and a file the user put in it
        (tmp / "model.json").write_text("{}")
    (tmp_path / "result" / "notes.txt").write_text("the user's")
    with pytest.raises(SrrrPinError, match=r"holds files this command did not write \(notes.txt\)"):
        check_output_folder(tmp_path / "result", ("model.json", "*.png"))
    # the CLI says so at once (no calibration first) and exits 2
    t0 = time.perf_counter()
    assert main(["calibrate", str(DATA / "example_lab" / "train"), "--out", "/proc/srrr-pin-out"]) == 2
    assert "cannot write in /proc" in capsys.readouterr().err and time.perf_counter() - t0 < 5
    assert main(["map", "--pose", "paper1", "--out", str(afile)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert main(["modes", "--pose", "paper1", "--out", str(tmp_path / "nowhere" / "f.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_a_folder_holds_the_old_result_or_the_new(tmp_path):
    out = tmp_path / "a" / "b"  # missing parents are made, as mkdir -p
    with atomic_folder(out) as tmp:
        (tmp / "r.txt").write_text("old")
    assert (out / "r.txt").read_text() == "old"
    with pytest.raises(RuntimeError), atomic_folder(out) as tmp:
        (tmp / "r.txt").write_text("half")
        raise RuntimeError("interrupted")
    assert (out / "r.txt").read_text() == "old" and sorted(os.listdir(out.parent)) == ["b"]  # no temporary left
    with atomic_folder(out) as tmp:
        (tmp / "r.txt").write_text("new")
    assert (out / "r.txt").read_text() == "new" and sorted(os.listdir(out.parent)) == ["b"]


def _children(pid) -> list:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


#: The command line, run once the package is imported: it says so on stderr, so that ``after_s`` counts from the
#: start of the command's work (on a loaded machine the imports alone took over a second, and a Ctrl-C there
#: is Python's, before srrr-pin's handler exists).
_RUN_AFTER_IMPORT = ("import sys; from srrr_pin.cli import main; print('imported', file=sys.stderr, flush=True); "
                     "sys.exit(main(sys.argv[1:]))")


def _interrupt(args, after_s, cwd):
    # a shell's background jobs (and some CI runners) start with Ctrl-C ignored: give the child a terminal's
    proc = subprocess.Popen([sys.executable, "-c", _RUN_AFTER_IMPORT, *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stderr.readline().strip() == "imported"
    time.sleep(after_s)
    children = _children(proc.pid)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, err, children


def _calibrate_args(out) -> list:
    return ["calibrate", str(DATA / "paper_ansys"), "--out", str(out), "--quiet", "--workers", "2"]


@pytest.fixture(scope="module")
def complete_calibration(tmp_path_factory):
    """One complete result of the calibration that the Ctrl-C tests interrupt (the old result each keeps)."""
    out = tmp_path_factory.mktemp("complete") / "cal"
    assert main(_calibrate_args(out)) == 0
    return out


@pytest.mark.parametrize("after_s", [1.0, 2.5, 4.0])  # reading the data, screening, fitting (it takes ~10 s)
def test_ctrl_c_during_calibrate_keeps_the_old_result_and_ends_the_workers(tmp_path, after_s, complete_calibration):
    out = tmp_path / "cal"
    args = _calibrate_args(out)
    shutil.copytree(complete_calibration, out)  # the old, complete result
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, err, children = _interrupt(args, after_s, tmp_path)
    assert code == 130, err
    assert err.strip().splitlines()[-1] == "srrr-pin: interrupted; nothing was written" and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["cal"]  # no temporary folder left
    time.sleep(0.5)
    alive = [c for c in children if Path(f"/proc/{c}").exists()]
    assert not alive, f"worker processes left: {alive}"


@pytest.mark.parametrize("after_s", [2.0, 5.0])
def test_ctrl_c_during_map_keeps_the_old_map(tmp_path, after_s):
    out = tmp_path / "map"
    old = ["map", "--pose", "paper1", "--out", str(out), "--xy-range", "-0.02:0.02:0.02", "--elements", "2"]
    assert main(old) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    slow = ["map", "--pose", "paper1", "--out", str(out), "--xy-range", "-0.1:0.1:0.005", "--exact"]
    code, err, _ = _interrupt(slow, after_s, tmp_path)
    assert code == 130, err
    assert "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["map"]


def test_atomic_files_get_the_permissions_of_a_plain_file(tmp_path):
    """A temporary file is owner-only (0600); the result must not be."""
    import os
    import stat

    from srrr_pin.io.outputs import atomic_file
    from srrr_pin.io.tables import write_frequency_csv

    old = os.umask(0o022)
    try:
        write_frequency_csv(tmp_path / "f.csv", [{"pose": "p", "freq_hz": [1.0, 2.0]}])
        with atomic_file(tmp_path / "g.txt") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(old)
    for name in ("f.csv", "g.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.csv", "g.txt"]  # no temporary left


#: A process whose first fork of the calibration's workers meets a Ctrl-C, delivered inside the parent's
#: after-fork hooks (where Python drops an exception as "ignored"); it says what it saw.
_CTRL_C_DURING_FORK = """
import os, signal
from srrr_pin.calibration.runner import Runner
state = {"sent": False}
def interrupt_once():
    if not state["sent"]:
        state["sent"] = True
        os.kill(os.getpid(), signal.SIGINT)
os.register_at_fork(after_in_parent=interrupt_once)
runner = Runner(2)
try:
    runner.call(abs, [(-1,), (-2,)])
    print("finished")
except KeyboardInterrupt:
    print("interrupted")
finally:
    runner.close(abort=True)
"""


def test_a_ctrl_c_while_the_workers_are_forked_interrupts_the_calibration():
    """Seen once in a fresh-clone suite: the Ctrl-C at 1 s was dropped, and calibrate ended with 0."""
    done = subprocess.run([sys.executable, "-c", _CTRL_C_DURING_FORK], capture_output=True, text=True, timeout=60,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert done.stdout.strip() == "interrupted", done.stdout + done.stderr
