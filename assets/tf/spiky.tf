# A high-frequency TF: narrow opaque spikes that post-classification under-samples
# (the case pre-integration is for, thesis Sect. 3.3).
0.000  0.0 0.0 0.0  0.0
0.295  0.0 0.0 0.0  0.0
0.300  1.0 0.2 0.2  0.9
0.305  0.0 0.0 0.0  0.0
0.495  0.0 0.0 0.0  0.0
0.500  0.2 1.0 0.2  0.9
0.505  0.0 0.0 0.0  0.0
0.695  0.0 0.0 0.0  0.0
0.700  0.2 0.2 1.0  0.9
0.705  0.0 0.0 0.0  0.0
1.000  0.0 0.0 0.0  0.0
