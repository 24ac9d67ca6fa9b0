"""Running fits serially or on a pool of worker processes."""

from __future__ import annotations

import signal
from contextlib import contextmanager


class Runner:
    """Runs fits serially or on a pool of worker processes."""

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self.pool = None
        if self.workers > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"),
                                            initializer=_ignore_interrupts)

    def call(self, function, arguments: list, done=None) -> list:
        """``function(*args)`` for every tuple of ``arguments``, on the pool when there is one."""
        if self.pool is None:
            out = []
            for args in arguments:
                out.append(function(*args))
                if done:
                    done()
            return out
        with _interrupts_held():
            futures = [self.pool.submit(function, *args) for args in arguments]
        out = []
        for f in futures:
            out.append(f.result())
            if done:
                done()
        return out

    def close(self, abort: bool = False):
        """Shut the pool down; ``abort``: end the worker processes now (an interrupt, an error)."""
        if self.pool is None:
            return
        if abort:
            # read before shutdown(), which sets both to None
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            manager = getattr(self.pool, "_executor_manager_thread", None)
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in processes:
                p.terminate()
            for p in processes:
                p.join(5)
            # the manager thread closes its wake-up pipe once it sees the workers gone; an exit before that races
            # with it (Python 3.11's _python_exit writes to the pipe as the thread closes it: EBADF on stderr)
            if manager is not None:
                manager.join(30)
        else:
            self.pool.shutdown()

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        """Close the pool: wait for it after a clean exit, end its workers now after an error or an interrupt."""
        self.close(abort=kind is not None)


@contextmanager
def _interrupts_held():
    """Ctrl-C held inside the block, then raised as usual when it ends.

    The first submit forks the workers, and a Ctrl-C that arrives during the fork is raised inside
    an after-fork hook (``logging``'s), where Python prints "Exception ignored" and drops it: the
    calibration then ran to its end.  Blocked, the signal waits and is raised as the block ends.
    """
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)


def _ignore_interrupts():
    """Workers leave Ctrl-C to the main process, which ends them (no traceback from each)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # forked while the main process held it
