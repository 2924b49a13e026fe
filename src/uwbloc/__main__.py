"""``python -m uwbloc``: the same as the ``uwbloc`` command."""

import sys

from uwbloc.cli import main

sys.exit(main())
