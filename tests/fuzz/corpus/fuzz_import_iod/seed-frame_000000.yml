%YAML:1.0
---
annotation:
   filename: "frame_000000.png"
   size:
      width: 1920
      height: 1080
   object:
      -
         name: person
         bndbox:
            xmin: 238
            ymin: 80
            xmax: 606
            ymax: 900
            depth: 1.7390000000000001e+00

#--split--#
frame_000002
