#!/usr/bin/env python
"""Evaluate a pushing policy on the training block and the unseen objects.

A thin command line over ``pushjax.evaluation``; ``python eval.py --help`` lists the options.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from pushjax.evaluation.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
