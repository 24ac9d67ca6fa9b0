"""Independent tasks run serially or on dask.distributed: the one runner of ``sweep`` and ``optimize``.

A task is a plain function of picklable arguments whose result is small (a design's map summary, an
optimiser start).  On a cluster each task is one Dask future; the results come back in the order of
the tasks, whatever order they finish in, so that a run is the same on any number of workers.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field


@dataclass
class Tasks:
    """Runs tasks in this process or on Dask: a context manager.

    Parameters
    ----------
    scheduler : str, optional
        ``'serial'`` (in this process), the address of a running dask scheduler, or None: a new
        LocalCluster of ``workers`` workers (one thread each), in this process where ``workers`` is
        None or 0.
    workers : int, optional
    processes : bool
        LocalCluster workers as processes (default) or threads of this process.
    client : dask.distributed.Client, optional
        Use this client (its cluster is left running); ``scheduler`` and ``workers`` are then ignored.
    warm_up : callable, optional
        Run once on every worker when the cluster starts (imports), so that the tasks' time is their own.

    Examples
    --------
    >>> with Tasks("serial") as tasks:
    ...     tasks.map(pow, [(2, 3), (3, 2)])
    [8, 9]
    >>> Tasks(workers=2).label
    'local:2'
    """

    scheduler: str | None = None
    workers: int | None = None
    processes: bool = True
    client: object = None
    warm_up: object = None
    _client: object = field(default=None, repr=False)  # the client this runner started, while it runs
    _cluster: object = field(default=None, repr=False)  # and its LocalCluster

    @property
    def serial(self) -> bool:
        return self.client is None and (self.scheduler == "serial" or (self.scheduler is None and not self.workers))

    @property
    def _running(self):
        """The client the tasks go to: the user's, else the one this runner started."""
        return self.client if self.client is not None else self._client

    @property
    def label(self) -> str:
        """``serial``, ``local:N``, ``client`` or the scheduler's address: where the tasks ran."""
        if self.client is not None:
            return "client"
        if self.serial:
            return "serial"
        return f"local:{self.workers}" if self.scheduler is None else self.scheduler

    def __enter__(self) -> Tasks:
        if self.serial:
            return self
        if self.client is None:
            from dask.distributed import Client, LocalCluster

            if self.scheduler is None:
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=self.processes,
                                             dashboard_address=":0", silence_logs=40)
            self._client = Client(self._cluster if self._cluster is not None else self.scheduler)
        if self.warm_up is not None:
            self._running.run(self.warm_up)
        return self

    def __exit__(self, *exc) -> None:
        for own in (self._client, self._cluster):  # the client first, then its cluster
            if own is not None:
                own.close()
        self._client = self._cluster = None

    def map(self, fn, arguments: list, key: str = "srrr-task", progress: str | None = None,
            unit: str = "task") -> list:
        """``[fn(*args) for args in arguments]``, in that order, on the cluster where there is one.

        Parameters
        ----------
        fn : callable
        arguments : list of tuple
        key : str
            Dask keys are ``{key}-{i}``: unique per batch within one client.
        progress : str, optional
            A tqdm bar on stderr with this label, one step per finished task.
        unit : str
            The bar's unit.
        """
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(arguments), desc=progress, unit=unit, file=sys.stderr)
        try:
            if self.serial:
                out = []
                for args in arguments:
                    out.append(fn(*args))
                    if bar is not None:
                        bar.update(1)
                return out
            from dask.distributed import as_completed

            client = self._running
            futures = [client.submit(fn, *args, key=f"{key}-{i}", pure=False) for i, args in enumerate(arguments)]
            index = {future.key: i for i, future in enumerate(futures)}
            results = [None] * len(futures)
            for future in as_completed(futures):
                results[index[future.key]] = future.result()
                if bar is not None:
                    bar.update(1)
            return results
        finally:
            if bar is not None:
                bar.close()
