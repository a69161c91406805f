"""``python -m blockrc``: the same as the ``blockrc`` command."""

import sys

from .cli.main import main

sys.exit(main())
