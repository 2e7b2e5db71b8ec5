"""Where a campaign's chunks run: this machine (a process pool) or a Dask distributed cluster."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Callable

from ...errors import AnalysisError
from .runners import run_chunk
from .spec import CampaignSpec, Sample, SampleResult


def chunks(samples: list[Sample], size: int) -> list[list[Sample]]:
    return [samples[i : i + size] for i in range(0, len(samples), size)]


def execute_local(spec: CampaignSpec, parts: list[list[Sample]], workers: int | None,
                  progress: Callable[[int], None]) -> list[SampleResult]:
    """The batch runner in this process (it threads in C); the python runner on a process pool."""
    out: list[SampleResult] = []
    workers = workers or os.cpu_count() or 1
    if spec.runner == "batch" or workers == 1 or len(parts) == 1:
        for part in parts:
            out += run_chunk(spec, part)
            progress(len(part))
        return out
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        for part, res in zip(parts, pool.map(run_chunk, [spec] * len(parts), parts)):
            out += res
            progress(len(part))
    return out


def connect(address: str, timeout: float = 10.0):
    """A dask.distributed Client of the scheduler at `address` (AnalysisError if unreachable)."""
    try:
        from distributed import Client
    except ImportError:
        raise AnalysisError("--scheduler needs dask.distributed: pip install 'smcgen[dask]'") from None
    try:
        return Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise AnalysisError(f"cannot reach the Dask scheduler at {address}: {err}") from None


def execute_dask(spec: CampaignSpec, parts: list[list[Sample]], address: str,
                 progress: Callable[[int], None]) -> list[SampleResult]:
    """Chunks as tasks of a dask.distributed cluster at `address` (e.g. tcp://127.0.0.1:8786)."""
    from distributed import as_completed

    client = connect(address)
    try:
        futures = [client.submit(run_chunk, spec, part, pure=False) for part in parts]
        sizes = {f.key: len(p) for f, p in zip(futures, parts)}
        out: list[SampleResult] = []
        for fut in as_completed(futures):
            out += fut.result()
            progress(sizes[fut.key])
        return out
    finally:
        client.close()
