"""C MuJoCo control steps/s with the synchronized generator: the float version (shipped) against
the array version (before 2026-12-18 20:00), alternating pairs. usage: python ... PAIRS"""
import subprocess, sys, json, re
code = {"float": "", "array": "from pushjax import servo; servo.advance_synchronized_one = lambda r, q, dt, v, a: servo.advance_synchronized(r, q, dt, v, a, __import__('numpy'))\n"}
res = {"float": [], "array": []}
for i in range(int(sys.argv[1])):
    for k in ("array", "float"):
        src = code[k] + "import sys; sys.argv=['bench_env.py','--cpu-mujoco']; import runpy; runpy.run_path('bench/bench_env.py', run_name='__main__')"
        out = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True).stdout
        print(k, out.strip().splitlines()[-3:], flush=True)
