"""Policy evaluation (``eval.py``): episodes on C MuJoCo or MJX, metrics, figures, video.

* ``runner``: episodes and per-object metrics (``MujocoRunner``, ``MjxRunner``, ``summarize``)
* ``stats``: the Wilson score interval of a success rate (the report's "95% CI")
* ``figures``: success bars, steps-to-success histograms, an episode trace (paper Figs. 8, 9, 12)
* ``video``: offscreen rendering to mp4
* ``cli``: the command line (``main(argv)``)
"""
