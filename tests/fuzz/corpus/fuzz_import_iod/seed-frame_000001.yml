%YAML:1.0
---
annotation:
   filename: "frame_000001.png"
   size:
      width: 1920
      height: 1080
   object:
      -
         name: person
         bndbox:
            xmin: 160
            ymin: 92
            xmax: 466
            ymax: 776
            depth: 4.2469999999999999e+00
      -
         name: person
         bndbox:
            xmin: 878
            ymin: 20
            xmax: 1228
            ymax: 802
            depth: 1.9430000000000001e+00

#--split--#
frame_000002
