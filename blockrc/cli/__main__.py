"""``python -m blockrc.cli``: the same as the ``blockrc`` command."""

import sys

from .main import main

sys.exit(main())
