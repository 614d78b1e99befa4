"""Matplotlib figures. Every function takes Axes (or a Figure) and returns the Figure; none
calls ``plt.show()``. The Agg backend is selected by the callers that save files."""
