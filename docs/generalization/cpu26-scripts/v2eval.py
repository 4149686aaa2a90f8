import sys
sys.path.insert(0, "runs/s26")
from gen2 import advance_synchronized_v2
from pushjax import servo
servo.advance_synchronized = advance_synchronized_v2
from pushjax.evaluation import cli
sys.exit(cli.main(sys.argv[1:]))
