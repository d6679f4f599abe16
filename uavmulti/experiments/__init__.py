"""Sweeps: one experiment over scenarios × team sizes × policies × seeds, in one command.

:mod:`.spec` reads and checks a sweep file (YAML, strict, every error before any cell starts);
:mod:`.cells` expands it into cells and runs one cell (train where needed, evaluate);
:mod:`.store` keeps finished cells on disk (one folder each, written atomically, never
recomputed); :mod:`.backends` runs the cells on a local process pool or on Ray;
:mod:`.table` writes ``table.csv`` and :mod:`.aggregate` the rest across seeds
(``summary.md`` with :mod:`.stats`, the figures of :mod:`.figures` from the cells' compact
data, :mod:`.celldata`, and ``reproduction.md``: :mod:`.reproduction`, the paper's claims in
:mod:`.paper_claims` tested by :mod:`.claims`); :mod:`.runner` ties them together;
:mod:`.readme` writes a sweep's committed tables into the README; :mod:`.command` is the
``uavmulti sweep`` and ``uavmulti sweep-readme`` subcommands. The sweep-file
format is described in :mod:`.spec`; ``sweeps/tiny.yaml`` and ``sweeps/paper.yaml`` are examples.
"""

from __future__ import annotations
