"""``python -m granstudy``: the same as the ``granstudy`` command."""

import sys

from .cli import main

sys.exit(main())
