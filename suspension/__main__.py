"""``python -m suspension``: the command line."""

import sys

from suspension.app.cli import main

sys.exit(main())
