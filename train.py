#!/usr/bin/env python
"""``python train.py``: the training command line of ``pushjax.training.cli`` (``--help``)."""
import sys

from pushjax.training.cli import *  # noqa: F401,F403  (the CLI's names, for tests and scripts)
from pushjax.training.cli import cli

if __name__ == "__main__":
    sys.exit(cli())
