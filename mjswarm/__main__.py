"""``python -m mjswarm``: the console script without installing it."""

import sys

from mjswarm.cli import main

sys.exit(main())
