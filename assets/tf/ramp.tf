# Linear grey ramp, opacity equal to the scalar.
0.0  0.0 0.0 0.0  0.0
1.0  1.0 1.0 1.0  1.0
