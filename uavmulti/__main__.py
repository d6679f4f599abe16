"""``python -m uavmulti``: the command line of :mod:`uavmulti.cli`."""

from .cli import main

raise SystemExit(main())
