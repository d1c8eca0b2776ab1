"""``python -m tens_ocp`` runs the command line."""

from .cli import main

raise SystemExit(main())
