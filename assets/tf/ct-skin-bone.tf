# Head CT, skin and bone (thesis Fig 2.7(c)): use with dataset.window = [-1024, 2000] HU, so
# scalar s = (HU + 1024) / 3024. Skin (about -200..100 HU, s 0.27-0.37) faint red; bone
# (above about 400 HU, s > 0.47) opaque ivory.
0.00  0.0 0.0 0.0   0.0
0.25  0.8 0.4 0.3   0.0
0.30  0.9 0.5 0.4   0.05
0.36  0.9 0.5 0.4   0.02
0.42  0.9 0.8 0.7   0.0
0.50  1.0 0.95 0.85 0.6
1.00  1.0 1.0 1.0   0.9
