# Opaque grey ramp: colour equal to the scalar, opacity 1: the classic MIP / MinIP display
# (the projected intensity itself, as on an X-ray film).
0.0  0.0 0.0 0.0  1.0
1.0  1.0 1.0 1.0  1.0
