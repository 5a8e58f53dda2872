# BuckyBall atoms: faint blue haze to opaque warm cores. `scalar r g b a`, all in [0, 1].
0.00  0.0 0.0 0.0  0.0
0.15  0.1 0.3 0.9  0.0
0.35  0.2 0.5 1.0  0.04
0.60  1.0 0.7 0.2  0.25
1.00  1.0 1.0 0.9  0.6
