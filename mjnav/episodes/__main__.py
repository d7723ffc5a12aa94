"""``python -m mjnav.episodes``: regenerate the shipped episode lists."""

from mjnav.episodes.lists import main

raise SystemExit(main())
