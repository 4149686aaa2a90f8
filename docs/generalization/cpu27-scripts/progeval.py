"""Prototype: eval.py with a second stall trigger, slow progress (runs/s27; not the shipped code).

Besides the shipped trigger (object still and pusher not closing over 5 steps), sample while over
the last W steps the object came closer to the target by less than P m and the pusher came no
closer to the object than P m. W = PROG_STEPS (default 10 = 0.5 s), P = PROG_M (default 0.01)."""
import os, sys
from collections import deque
import numpy as np
from pushjax import stall_exploration as S

W = int(os.environ.get("PROG_STEPS", 10)); P = float(os.environ.get("PROG_M", 0.01))
_orig_init, _orig_reset, _orig_check = S.StallExploringPolicy.__init__, S.StallExploringPolicy.reset, S.StallExploringPolicy._record_and_check

def __init__(self, *a, **k):
    _orig_init(self, *a, **k)
    self._d2s = deque(maxlen=W + 1); self._d1w = deque(maxlen=W + 1)

def reset(self, key):
    _orig_reset(self, key); self._d2s.clear(); self._d1w.clear()

def _record_and_check(self, obs):
    still = _orig_check(self, obs)
    o = np.asarray(obs)
    self._d2s.append(float(o[self._d2])); self._d1w.append(float(o[self._d1]))
    slow = (len(self._d2s) == self._d2s.maxlen and float(o[self._d2]) > self._radius
            and self._d2s[0] - self._d2s[-1] < P and self._d1w[0] - self._d1w[-1] < P)
    return still or slow

S.StallExploringPolicy.__init__, S.StallExploringPolicy.reset, S.StallExploringPolicy._record_and_check = __init__, reset, _record_and_check
from pushjax.evaluation import cli
sys.exit(cli.main(sys.argv[1:]))
