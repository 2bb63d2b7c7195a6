"""Run a campaign: each missing run as a whole co-simulation on a Dask worker.

The runs go to a :class:`distributed.LocalCluster` of ``workers`` processes (one thread
each) by default, to a running Dask scheduler when its address is given, or are flown one
after another in this process when ``workers`` is 0. Each finished run is written to
``DIR/runs/`` as soon as it comes back (see :mod:`cosim_formation.sweep.store`), so an
interrupted campaign, started again with the same command, flies the missing runs only.
A run that fails (an FMU that crashes or hangs in its host process is such a run), or
whose worker dies, is recorded with its error and the campaign goes on; started again,
the campaign does not fly it again unless asked (``retry_failed``: the runs whose status
is ``failed`` or ``error``). At the end the table ``DIR/runs.csv`` and the report are
written from the recorded runs.

Only a few runs are handed to the scheduler at a time (``2 x workers``, at least 4), so
a campaign of any size needs little memory, and an interruption loses at most those.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim_formation.errors import CosimError
from cosim_formation.fmu.reuse import reused_instances
from cosim_formation.sweep import sampling
from cosim_formation.sweep.campaign import LoadedCampaign
from cosim_formation.sweep.report import write_report
from cosim_formation.sweep.store import TABLE, RunStore, write_table
from cosim_formation.sweep.worker import execute_run, execute_run_on_worker

#: seconds to wait for a scheduler given by address
CONNECT_TIMEOUT = 20.0
#: the statuses of the recorded runs that ``retry_failed`` flies again
RETRIED = ("failed", "error")


@dataclass(frozen=True)
class CampaignResult:
    """What a call of :func:`run_campaign` did.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    table : Path
        ``runs.csv``.
    records : list of dict
        Every recorded run of the campaign, by run number.
    executed : int
        Runs flown by this call.
    skipped : int
        Runs found already recorded, not flown again.
    total : int
        Runs of the whole campaign.
    report : list of Path
        The report files written.

    """

    out_dir: Path
    table: Path
    records: list[dict[str, Any]]
    executed: int
    skipped: int
    total: int
    report: list[Path]

    @property
    def complete(self) -> bool:
        """True when every run of the campaign is recorded."""
        return len(self.records) == self.total

    @property
    def failed(self) -> int:
        """Number of recorded runs whose status is not ``ok``."""
        return sum(r["status"] != "ok" for r in self.records)


@contextlib.contextmanager
def _children_ignore_sigint() -> Iterator[None]:
    """Worker processes started in the block ignore SIGINT (the terminal's Ctrl-C).

    An ignored signal stays ignored across ``exec``, so the workers do not each print a
    traceback; this process stops them when it is interrupted.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def check_security(scheduler: str | None, security: Any) -> None:
    """Refuse a ``tls://`` address without certificates, and certificates without one."""
    if scheduler is None:
        if security is not None:
            raise CosimError("--tls-ca, --tls-cert and --tls-key are for --scheduler "
                             "tls://HOST:PORT (a local cluster stays on this machine)")
        return
    tls = scheduler.startswith("tls://")
    if tls and security is None:
        raise CosimError(f"--scheduler {scheduler}: a tls:// scheduler needs --tls-ca, "
                         "--tls-cert and --tls-key")
    if security is not None and not tls:
        raise CosimError(f"--scheduler {scheduler}: with TLS certificates the address must "
                         "start with tls://")


@contextlib.contextmanager
def dask_client(*, workers: int | None, scheduler: str | None,
                security: Any = None) -> Iterator[Any]:
    """A Dask client on a new local cluster, or on the scheduler at ``scheduler``.

    The local cluster (``workers`` processes, one thread each, no dashboard, ignoring
    SIGINT) is closed on exit, whatever happens; a remote scheduler is left running.
    ``security`` (a :class:`distributed.security.Security`) is for a ``tls://`` scheduler.
    """
    from dask.distributed import Client, LocalCluster

    check_security(scheduler, security)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, security=security)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise CosimError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") \
                from exc
        with contextlib.closing(client):
            yield client
        return
    with _children_ignore_sigint():
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR, host="127.0.0.1",
                               # its HTTP server on a free port, not on 8787 (maybe taken)
                               scheduler_kwargs={"dashboard_address": ":0"})
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def run_campaign(loaded: LoadedCampaign, *, out_dir: str | os.PathLike[str],
                 workers: int | None = None, scheduler: str | None = None,
                 progress: bool = False, max_runs: int | None = None,
                 report: bool = True, client: Any = None,
                 on_record: Callable[[dict[str, Any]], None] | None = None,
                 security: Any = None, retry_failed: bool = False,
                 force: bool = False) -> CampaignResult:
    """Fly the campaign's missing runs, then write the table and the report.

    Parameters
    ----------
    loaded : LoadedCampaign
        The campaign.
    out_dir : path-like
        Output folder (``runs/``, ``runs.csv``, the report).
    workers : int, optional
        Worker processes of the local cluster (all cores when None); 0 flies the runs one
        after another in this process, without Dask.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); ``workers`` is then
        ignored. The workers must see the plant FMUs at the same paths.
    progress : bool
        Show a progress bar of the runs (tqdm, on stderr).
    max_runs : int, optional
        Fly at most this many of the missing runs in this call, spread over the grid
        (:func:`cosim_formation.sweep.sampling.run_order`).
    report : bool
        Write the report (figures, percentiles) besides the table.
    client : distributed.Client, optional
        A Dask client to use (left open); ``workers`` and ``scheduler`` are then ignored.
    on_record : callable, optional
        Called with each run's record once it is written.
    security : distributed.security.Security, optional
        TLS certificates and keys for a ``tls://`` scheduler.
    retry_failed : bool
        Also fly again the recorded runs whose status is one of :data:`RETRIED` (their
        record is replaced); by default a recorded run is never flown again.
    force : bool
        Start again in a folder holding another campaign's runs (removed) or other files.

    Returns
    -------
    CampaignResult

    """
    out = Path(out_dir)
    campaign = loaded.campaign
    total = campaign.total_runs
    store = RunStore(out, fingerprint=loaded.fingerprint, source=str(loaded.path),
                     force=force)
    done = store.finished(total)
    if retry_failed:
        done = {i: r for i, r in done.items() if r.get("status") not in RETRIED}
    # spread over the grid: the first runs flown (and --max-runs) cover it, not one cell
    missing = [i for i in sampling.run_order(campaign) if i not in done]
    if max_runs is not None:
        missing = missing[:max_runs]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=len(done), unit="run",
                   desc=campaign.title or loaded.path.stem, dynamic_ncols=True)
    failed = sum(r["status"] != "ok" for r in done.values())

    def record(rec: dict[str, Any]) -> None:
        nonlocal failed
        store.write(rec)
        failed += rec["status"] != "ok"
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=failed, refresh=False)
        if on_record is not None:
            on_record(rec)

    try:
        if missing and client is not None:
            _on_dask(client, loaded, missing, record)
        elif missing and workers == 0 and scheduler is None:
            with reused_instances():  # FMU instances reset between runs, not instantiated
                for run in sampling.specs(loaded, missing):
                    record(execute_run(run, base=loaded.base_path, fmu_dirs=loaded.fmu_dirs))
        elif missing:
            with dask_client(workers=workers, scheduler=scheduler,
                             security=security) as client:
                _on_dask(client, loaded, missing, record)
    finally:
        if bar is not None:
            bar.close()
    records = [r for _, r in sorted(store.finished(total).items())]
    table = write_table(out / TABLE, records, campaign.columns)
    written = write_report(out, records, loaded) if report else []
    return CampaignResult(out_dir=out, table=table, records=records,
                          executed=len(missing), skipped=len(done), total=total,
                          report=written)


def _on_dask(client: Any, loaded: LoadedCampaign, missing: list[int],
             record: Callable[[dict[str, Any]], None]) -> None:
    """Submit the missing runs a few at a time; record each as it completes."""
    from dask.distributed import as_completed

    n_workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
    window = max(4, 2 * n_workers)
    queue = iter(missing)
    index_of: dict[str, int] = {}
    completed = as_completed()
    prefix = f"cosim-run-{loaded.fingerprint[:12]}"

    def submit_next() -> None:
        index = next(queue, None)
        if index is None:
            return
        future = client.submit(execute_run_on_worker, sampling.spec(loaded, index),
                               base=loaded.base_path, fmu_dirs=loaded.fmu_dirs,
                               key=f"{prefix}-{index}", retries=0)
        index_of[future.key] = index
        completed.add(future)

    for _ in range(window):
        submit_next()
    for future in completed:
        index = index_of.pop(future.key)
        try:
            rec = future.result()
        except Exception as exc:  # the worker died or could not run the task: its record
            run = sampling.spec(loaded, index)
            rec = {"run": index, "status": "error", "error": f"{type(exc).__name__}: {exc}",
                   "scenario_seed": run.scenario_seed, "parameters": dict(run.values),
                   "metrics": {}}
        future.release()
        record(rec)
        submit_next()
