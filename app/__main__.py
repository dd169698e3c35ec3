"""``python -m app`` runs the psalmv command line."""

from app.cli import main

main()
