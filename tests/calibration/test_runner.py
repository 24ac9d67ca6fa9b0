"""The pool of worker processes: an abort ends the workers and the pool's manager thread before it returns."""

import time

from srrr_pin.calibration.runner import Runner


def test_an_abort_ends_the_workers_and_the_manager_thread_before_it_returns():
    """A manager thread still closing its wake-up pipe at interpreter exit races with Python 3.11's exit hook,
    which writes to that pipe: "OSError: [Errno 9] Bad file descriptor" after the interrupt's message (CI saw it)."""
    runner = Runner(2)
    futures = [runner.pool.submit(time.sleep, 30) for _ in range(4)]
    processes = list(runner.pool._processes.values())
    manager = runner.pool._executor_manager_thread
    wakeup = runner.pool._executor_manager_thread_wakeup
    assert manager.is_alive() and len(processes) == 2
    t0 = time.perf_counter()
    runner.close(abort=True)
    assert time.perf_counter() - t0 < 20  # not the 30 s of the work
    assert not any(p.is_alive() for p in processes)
    assert not manager.is_alive() and wakeup._closed
    assert all(f.done() for f in futures)
