"""``python -m uwbloc.cli``: the ``uwbloc`` command, as ``python -m uwbloc`` is."""

from uwbloc.cli.main import main

raise SystemExit(main())
