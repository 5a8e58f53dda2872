# Visible at every scalar, including 0: a constant volume (which normalises to 0) shows.
0.0  0.6 0.7 0.9  0.05
1.0  1.0 1.0 1.0  0.3
