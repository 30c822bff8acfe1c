"""The check of an output file's directory, for the parameters that name one (the MCAP
recording, the Rerun file): ROS-free."""

from __future__ import annotations

import os
from pathlib import Path


def directory_problem(name: str, path: Path) -> str:
    """Why the directory of the output file ``path`` cannot be written or created ('' if
    it can); ``name`` is the parameter the message names."""
    parent = path.absolute().parent
    ancestor = parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{name}: cannot create the directory {str(parent)!r}: {str(ancestor)!r} is a file"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        what = "write to" if ancestor == parent else "create the directory"
        return f"{name}: cannot {what} {str(parent)!r}: {str(ancestor)!r} is not writable"
    return ""
