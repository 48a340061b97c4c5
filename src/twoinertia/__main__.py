"""``python -m twoinertia`` runs the command-line interface."""

import sys

from twoinertia.cli import main

sys.exit(main())
