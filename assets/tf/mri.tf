# T1 MRI head (ch2): scalp and soft tissue translucent, brain brighter.
0.00  0.0 0.0 0.0  0.0
0.10  0.6 0.5 0.4  0.0
0.25  0.8 0.6 0.5  0.03
0.50  0.9 0.8 0.7  0.08
1.00  1.0 1.0 1.0  0.3
