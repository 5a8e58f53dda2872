# A spike exactly one TF entry wide (entry 128 of 256 is opaque, its neighbours empty).
0.0                  0 0 0 0
0.49803921568627452  0 0 0 0
0.50196078431372548  1 0.8 0.2 1
0.50588235294117645  0 0 0 0
1.0                  0 0 0 0
