"""``python -m pipelines.cli``: the ``softreach`` command."""

import sys

from pipelines.cli import main

sys.exit(main())
