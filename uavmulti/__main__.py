"""``python -m uavmulti``: the command line of :mod:`uavmulti.cli.app`."""

from .cli.app import run

run()
