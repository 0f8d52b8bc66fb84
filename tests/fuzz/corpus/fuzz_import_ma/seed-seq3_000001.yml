%YAML:1.0
---
annotation:
   filename: "seq3_000001.png"
   size:
      width: 960
      height: 540
   object:
      -
         name: person
         bndbox:
            xmin: 80
            ymin: 46
            xmax: 233
            ymax: 388
            depth: 4.2469999999999999e+00
      -
         name: crutches
         bndbox:
            xmin: 439
            ymin: 10
            xmax: 614
            ymax: 401
            depth: -1

#--split--#
seq1_000000
