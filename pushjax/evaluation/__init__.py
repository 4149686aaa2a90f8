"""Policy evaluation (``eval.py``): episodes on C MuJoCo or MJX, metrics, figures, video.

* ``runner``: episodes and per-object metrics (``MujocoRunner``, ``MjxRunner``, ``summarize``)
* ``figures``: success bars, steps-to-success histograms, an episode trace (paper Figs. 8, 9, 12)
* ``video``: offscreen rendering to mp4
* ``cli``: the command line (``main(argv)``)
"""
