# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""gkshot: a shot of gkrender and gkdenoise tasks on a farm.

A shot plan (a JSON file, docs/farm.md) becomes a graph of tasks: renders
(each frame's two halves may be two tasks), guides for another renderer's
frames, and denoises whose temporal window depends on exactly the renders it
reads. The graph runs on Dask distributed, or is exported as an Open Job
Description template. Each task runs gkrender or gkdenoise as a process.
"""

__version__ = "0.1.0"
