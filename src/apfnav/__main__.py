"""``python -m apfnav``."""

from apfnav.cli import main

raise SystemExit(main())
