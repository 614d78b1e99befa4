"""Matplotlib figures. Every function takes Axes (or a Figure) and returns the Figure; none
calls ``plt.show()``. The Agg backend is selected by the callers that save files.

:mod:`.results` (Table I, distributions, success vs time, sweep heat maps, ``write_figures``),
:mod:`.plan_pictures` (the plan pictures of a results folder, from its plan files),
:mod:`.roadmap` (one plan: Figs. 2, 3 and 6), :mod:`.locomotion` (one simulation: views and
time series) and :mod:`.animation` (its GIF and the paper's snapshot strip)."""
