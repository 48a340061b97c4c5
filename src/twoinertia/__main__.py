"""``python -m twoinertia`` runs the command-line interface (`twoinertia.cli.run`)."""

from twoinertia.cli import run

run()
