"""Things made once per test run, shared by every pytest-xdist worker (and by a serial run).

A build of an example (model, generated C, compiled extension) takes seconds to minutes; with
`-n 2` each worker process would otherwise make its own. `made_once(factory, key, make)` makes the
folder `key` once per run under a folder every worker of the run sees, holding a file lock
(filelock) while one worker makes it, the pattern of pytest-xdist's documentation ("Making session
scoped fixtures execute only once"). What is made there is read-only for the tests: a test that
changes a file copies it into its own tmp_path first.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from filelock import FileLock

DONE = ".made"  # written last: a folder without it was left half made (its maker failed)


def shared_root(factory: pytest.TempPathFactory) -> Path:
    """The run's shared folder: beside the workers' own base folders under xdist, else inside the
    session's base folder (never a folder an earlier run left)."""
    base = factory.getbasetemp()
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "shared"
    root.mkdir(parents=True, exist_ok=True)
    return root


def made_once(factory: pytest.TempPathFactory, key: str, make: Callable[[Path], None]) -> Path:
    """The folder `key` of the run's shared folder, filled by make(folder) by the first caller.

    Later callers, in this process or another worker, wait for the lock and get the made folder.
    When make raises (a build error, a skip), the folder is left unmarked and the next caller
    tries again, so every test that needs it reports the same error.
    """
    folder = shared_root(factory) / key
    with FileLock(str(folder) + ".lock"):
        if not (folder / DONE).exists():
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir(parents=True)
            make(folder)
            (folder / DONE).touch()
    return folder
