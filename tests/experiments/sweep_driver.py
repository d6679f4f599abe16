"""A sweep driver run as a subprocess by the signal tests: read what it still prints, bounded.

A driver that does not exit (the failure these tests exist to catch) must fail its test, not
hang the suite: :func:`rest_of_stderr` reads on a thread and, past ``within`` seconds, kills
the driver (its workers die with it) and fails with what it had printed.
"""

from __future__ import annotations

import subprocess
import threading


def rest_of_stderr(proc: subprocess.Popen[str], within: float = 120.0) -> str:
    """Everything ``proc`` prints on stderr until it closes it; an AssertionError (after
    killing ``proc``) when that takes longer than ``within`` seconds."""
    assert proc.stderr is not None
    stream = proc.stderr
    chunks: list[str] = []
    reader = threading.Thread(target=lambda: chunks.append(stream.read()), daemon=True)
    reader.start()
    reader.join(within)
    if reader.is_alive():
        proc.kill()
        reader.join(10)
        raise AssertionError(
            f"the sweep driver did not exit within {within:.0f} s of the signal; it printed: "
            f"{''.join(chunks)!r}"
        )
    return "".join(chunks)
