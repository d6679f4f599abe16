"""The command line's own error (a user error found by the CLI, printed as one line, exit 2)
and the exit statuses of the command line and the ``train/`` scripts."""

from __future__ import annotations

__all__ = ["CLIError", "EXIT_INTERRUPTED", "EXIT_USAGE"]

#: Exit status of bad input (one line ``uavmulti: error: ...``).
EXIT_USAGE = 2
#: Exit status of a run stopped by Ctrl-C (what was finished is kept; a training run resumes).
EXIT_INTERRUPTED = 130


class CLIError(Exception):
    """A user error found by the CLI itself; printed as one line, exit 2."""
