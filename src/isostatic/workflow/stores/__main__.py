"""``python -m isostatic.workflow.stores``: see :func:`isostatic.workflow.stores.main`."""

import sys

from isostatic.workflow.stores._cli import main

sys.exit(main())
