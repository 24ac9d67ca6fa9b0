"""Every notebook in ``notebooks/`` runs from top to bottom without an error.

Each is executed with nbclient in a kernel of this very interpreter (a kernel
spec written for the test, so that no other Jupyter installation is picked up),
with ``notebooks/`` as working directory.  New notebooks are picked up by name.
"""

import json
import sys
import time
from pathlib import Path

import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
KERNEL = "srrr-pin-test"
#: Seconds one cell may take before the notebook counts as failed.
CELL_TIMEOUT = 600


@pytest.fixture(scope="session")
def kernel_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("kernels")
    spec = root / KERNEL
    spec.mkdir()
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": f"srrr-pin ({sys.executable})",
        "language": "python",
    }))
    return [str(root)]


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebook_runs(path, kernel_dirs):
    nb = nbformat.read(path, as_version=4)
    km = KernelManager(kernel_name=KERNEL, kernel_spec_manager=KernelSpecManager(kernel_dirs=kernel_dirs))
    client = NotebookClient(nb, km=km, timeout=CELL_TIMEOUT, allow_errors=False,
                            resources={"metadata": {"path": str(NOTEBOOKS)}})
    start = time.perf_counter()
    try:
        client.execute()  # raises CellExecutionError (with the traceback) on the first failing cell
    finally:  # nbclient leaves a kernel it was given running: seven idle kernels stayed alive to the suite's end
        if km.has_kernel:
            km.shutdown_kernel(now=True)
    elapsed = time.perf_counter() - start
    print(f"{path.name}: {elapsed:.1f} s")
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert outputs, f"{path.name} shows nothing"
