"""``python -m skcontact``: the same as the ``skcontact`` command."""

import sys

from .cli import main

sys.exit(main())
