# Hypertexture soft regions (thesis Sect. 4.3, Figs 4.14, 4.25): transparent at density 0
# (so distance leaping up to the soft region stays exact), dark red through orange to a
# near-opaque pale yellow where the modulated density reaches 1.
0.00  0.0 0.0 0.0  0.0
0.05  0.3 0.0 0.0  0.0
0.25  0.7 0.1 0.0  0.08
0.50  1.0 0.4 0.05 0.25
0.75  1.0 0.7 0.2  0.55
1.00  1.0 0.95 0.7 0.9
