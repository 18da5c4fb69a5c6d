"""``python -m advrob``: the ``advrob`` command (see :mod:`advrob.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
