import sys

from biofilm.cli import main

# Guarded: mpi4py.futures' workers import the manager's main module (as __worker__) to unpickle
# tasks; they must not run the command line themselves.
if __name__ == "__main__":
    sys.exit(main())
