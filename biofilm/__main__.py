import sys

from biofilm.cli import main

sys.exit(main())
