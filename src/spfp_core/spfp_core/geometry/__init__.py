"""Closed curves and what is measured on them: parametric and spline paths (`parametric`, `spline` and its
checks), arc length, the curve with its projection and normal frame (`curve`), and the path following
output of a point near a curve (`implicit`)."""
