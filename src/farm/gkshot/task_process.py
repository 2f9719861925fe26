# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""What a worker does with a task: run its program as a process with the
worker's thread count. Self-contained (the standard library only), because
gkshot sends this module to Dask workers by value: they need Python and
Dask, not gkshot."""

import ctypes
import os
import signal
import subprocess
import time

_PR_SET_PDEATHSIG = 1
try:  # looked up here: the child of a threaded worker must not dlopen
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):
    _prctl = None


class TaskFailed(Exception):
    """A task's program exited non-zero; the message carries its stderr."""


def _die_with_parent() -> None:
    """Runs in the child before exec: the kernel sends it SIGTERM when the
    worker dies (a killed worker must not leave a render that finishes and
    writes later, beside the retry). gkrender and gkdenoise remove their
    temporaries on SIGTERM."""
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def run_task(key: str, argv_without_threads: list, threads: int, *dependencies) -> dict:
    """Runs one task with `threads` threads (the cores its slot holds);
    `dependencies` are the results of the tasks it waits for (Dask passes
    them; only their completion matters). Returns the task's timing for the
    shot's report. The process gets a session of its own, so that a Ctrl-C
    meant for gkshot or a worker does not make it write a partial frame."""
    argv = [argv_without_threads[0], "--threads", str(threads)] + list(
        argv_without_threads[1:])
    start = time.monotonic()
    process = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=_die_with_parent,
                             start_new_session=True)
    seconds = time.monotonic() - start
    if process.returncode != 0:
        tail = "\n".join(process.stderr.strip().splitlines()[-15:])
        raise TaskFailed(f"{key}: exit status {process.returncode} from\n  "
                         f"{' '.join(argv)}\n{tail}")
    return {"key": key, "seconds": seconds, "threads": threads, "pid": os.getpid(),
            "host": os.uname().nodename}
