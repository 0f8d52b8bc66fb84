%YAML:1.0
---
annotation:
   filename: "seq1_000000.png"
   size:
      width: 960
      height: 540
   object:
      -
         name: pedestrian
         bndbox:
            xmin: 119
            ymin: 40
            xmax: 303
            ymax: 450
            depth: 1.7390000000000001e+00

#--split--#
seq1_000000
