# Hydrogen 3d_z2 density: translucent outer shell, orange lobes.
0.00  0.0 0.0 0.0  0.0
0.10  0.0 0.2 0.6  0.0
0.30  0.2 0.4 1.0  0.02
0.55  1.0 0.5 0.1  0.08
0.80  1.0 0.9 0.3  0.35
1.00  1.0 1.0 1.0  0.7
