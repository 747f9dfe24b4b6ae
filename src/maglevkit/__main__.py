"""``python -m maglevkit`` runs the ``maglev`` command."""

import sys

from maglevkit.cli import main

sys.exit(main())
