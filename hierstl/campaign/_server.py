"""Imported by the forkserver of the job processes (:data:`hierstl.campaign.run.PRELOAD`): has
the forkserver killed when the worker that started it dies
(:func:`hierstl.isolation.die_with_parent`), so that its job processes, each of which dies with
its own parent, die too. Its children otherwise keep it alive: each holds the forkserver's
"alive" pipe, so it would outlive its worker as long as a job runs.

Imported anywhere else (not from a forkserver's main loop), it does nothing.
"""

from __future__ import annotations

import traceback
from pathlib import Path

from hierstl.isolation import die_with_parent

if any(frame.name == "main" and Path(frame.filename).parts[-2:] == ("multiprocessing",
                                                                   "forkserver.py")
       for frame in traceback.extract_stack()):
    die_with_parent()
