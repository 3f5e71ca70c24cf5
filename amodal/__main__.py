"""``python -m amodal`` runs the CLI."""
import sys

from amodal.cli import main

sys.exit(main())
