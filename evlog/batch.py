"""Many recordings at once: one after the other, in N processes, or on a Dask cluster.

Each way gives the same files: docs/commands.md#evlog-process.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from evlog.allocator import keep_large_buffers
from evlog.config import Config, Tree, load_config
from evlog.errors import ConfigError, EvlogError
from evlog.interrupts import busy, exit_code, install_worker_handlers
from evlog.pipeline import RunSummary, process_recording

__all__ = ["Job", "JobResult", "run_jobs"]


@dataclass(frozen=True, slots=True)
class Job:
    """One recording to process."""

    source: Path
    target: Path
    csv_dir: Path | None
    force: bool
    strict: bool = False
    """Fail on any damage, skipped frame or invalid reading (no output written)."""


@dataclass(frozen=True, slots=True)
class JobResult:
    """What became of one job: its summary, or the error that stopped it."""

    job: Job
    summary: RunSummary | None
    error: str | None

    @property
    def ok(self) -> bool:
        """Whether the run completed."""
        return self.error is None


def run_job(job: Job, config: Config | Tree) -> JobResult:
    """Process one recording; evlog's own errors become a failed result.

    ``config``: a :class:`Config`, or its plain tree (what crosses to other processes).
    """
    keep_large_buffers()  # a worker process is the CLI's peer (evlog.allocator)
    try:
        if not isinstance(config, Config):
            config = load_config(base=config, base_name="the batch's config")
        summary = process_recording(
            job.source, job.target, config, csv_dir=job.csv_dir, force=job.force,
            strict=job.strict,
        )  # fmt: skip
    except EvlogError as err:
        return JobResult(job, None, str(err))
    return JobResult(job, summary, None)


def _plain(config: Config) -> Tree:
    """The config as plain nested data, to send to another process."""
    return {section: dict(keys) for section, keys in config.tree.items()}


def _worker_job(job: Job, config: Tree) -> JobResult:
    """:func:`run_job` in a worker process.

    An interrupt (SIGINT, SIGTERM) unwinds the job, which removes its unfinished
    outputs, then ends the worker with the signal's exit code.
    """
    try:
        with busy():
            return run_job(job, config)
    except KeyboardInterrupt as err:
        os._exit(exit_code(err))


def _in_processes(jobs: Sequence[Job], config: Config, workers: int) -> Iterator[JobResult]:
    # spawn, not fork: the parent may hold threads (a writer, numba's), and a forked
    # child would inherit their locks
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=install_worker_handlers,
        initargs=(os.getpid(),),  # a worker stops when this process dies
    ) as pool:
        futures = {pool.submit(_worker_job, job, _plain(config)): job for job in jobs}
        finished = False
        try:
            for future in as_completed(futures):
                try:
                    yield future.result()
                # result() re-raises whatever the worker raised (or BrokenProcessPool): one
                # job's failure, of any kind, is its result and must not stop the batch
                except Exception as err:  # noqa: BLE001
                    yield JobResult(futures[future], None, f"worker failed: {err!r}")
            finished = True
        finally:
            if not finished:  # interrupted (or abandoned): stop the workers' jobs too
                for future in futures:
                    future.cancel()
                for child in multiprocessing.active_children():
                    child.terminate()


def _on_dask(
    jobs: Sequence[Job], config: Config, address: str, timeout: float
) -> Iterator[JobResult]:
    try:
        import distributed  # noqa: PLC0415  (an optional extra)
    except ImportError as err:
        raise ConfigError("--dask needs the optional extra: pip install 'evlog[dask]'") from err
    try:
        client = distributed.Client(address, timeout=timeout)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError) as err:
        raise ConfigError(f"--dask {address}: no Dask scheduler answers there ({err})") from err
    with client:
        futures = client.map(run_job, list(jobs), config=_plain(config), pure=False)
        job_of = dict(zip((f.key for f in futures), jobs, strict=True))
        for future in distributed.as_completed(futures):  # type: ignore[no-untyped-call]
            try:
                yield future.result()
            # result() re-raises whatever the remote worker raised: one job's failure, of
            # any kind, is its result and must not stop the batch
            except Exception as err:  # noqa: BLE001
                yield JobResult(job_of[future.key], None, f"worker failed: {err!r}")


def run_jobs(
    jobs: Sequence[Job],
    config: Config,
    *,
    workers: int = 1,
    dask_address: str | None = None,
    dask_timeout: float = 10.0,
    on_result: Callable[[JobResult], object] | None = None,
) -> list[JobResult]:
    """Run ``jobs`` and return their results in the jobs' order.

    ``workers``: processes on this machine (1: in this process, one after the other);
    ``dask_address``: a Dask scheduler to send one task per recording to instead,
    ``dask_timeout``: how long to try reaching it, in seconds.
    ``on_result`` is called as each job ends.
    """
    if workers < 1:
        raise ConfigError(f"--jobs must be at least 1, got {workers!r}")
    if dask_address is not None:
        results: Iterator[JobResult] = _on_dask(jobs, config, dask_address, dask_timeout)
    elif workers == 1 or len(jobs) == 1:
        results = (run_job(job, config) for job in jobs)
    else:
        results = _in_processes(jobs, config, min(workers, len(jobs)))
    done: dict[Path, JobResult] = {}
    for result in results:
        done[result.job.target] = result
        if on_result is not None:
            on_result(result)
    return [done[job.target] for job in jobs]
