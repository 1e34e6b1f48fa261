"""Classic curve families: Bézier, Hermite, cubic splines, B-spline/NURBS, rational Bézier."""
