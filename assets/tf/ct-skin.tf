# Head CT, skin only (thesis Fig 2.7(a) as fuzzy): window [-1024, 2000] HU.
0.00  0.0 0.0 0.0  0.0
0.26  0.9 0.6 0.5  0.0
0.31  0.9 0.6 0.5  0.4
1.00  0.9 0.6 0.5  0.4
