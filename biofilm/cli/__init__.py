"""The ``biofilm`` command line: one module per subcommand (see :mod:`biofilm.cli.main`).

The only code that imports every science package; nothing imports it.
"""

from biofilm.cli.main import main

__all__ = ["main"]
