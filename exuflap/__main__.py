"""``python -m exuflap ...`` is the ``exuflap`` command."""
import sys

from .cli import main

sys.exit(main())
