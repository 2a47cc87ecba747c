"""The `twolink` command line: a module per group of commands (fmus, simulate, compare, ssp, sweep, bench),
shared options in options.py, assembled by main.py."""
from orchestrator.cli.main import main

__all__ = ["main"]
