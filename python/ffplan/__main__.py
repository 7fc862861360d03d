"""``python -m ffplan``: the same command line as the ``ffplan`` console script."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
