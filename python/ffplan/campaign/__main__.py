"""python -m ffplan.campaign montecarlo|atlas ... (the same commands as ffplan montecarlo|atlas)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
