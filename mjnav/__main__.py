"""``python -m mjnav``: the command line."""

from mjnav.cli import main

raise SystemExit(main())
