"""``python -m pushjax.deploy``: the real-robot deployment CLI (see ``pushjax.real.deploy``)."""
import sys

from pushjax.real.deploy import main

if __name__ == "__main__":
    sys.exit(main())
