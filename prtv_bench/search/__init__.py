"""Polygon search: Algorithms 3 and 4 of the paper (support-polygon random tree with
variable nominal length)."""
