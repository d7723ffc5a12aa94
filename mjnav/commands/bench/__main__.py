"""``python -m mjnav.commands.bench``: what each worker process runs (and ``mjnav bench``)."""

from mjnav.commands.bench import main

raise SystemExit(main())
