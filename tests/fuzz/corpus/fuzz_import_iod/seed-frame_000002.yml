%YAML:1.0
---
annotation:
   filename: "frame_000002.png"
   size:
      width: 1920
      height: 1080
   object:
      -
         name: person
         bndbox:
            xmin: 226
            ymin: 2
            xmax: 582
            ymax: 796
            depth: 3.3919999999999999e+00
      -
         name: person
         bndbox:
            xmin: 820
            ymin: 328
            xmax: 1072
            ymax: 890
            depth: 1.6759999999999999e+00
      -
         name: person
         bndbox:
            xmin: 1626
            ymin: 330
            xmax: 1906
            ymax: 954
            depth: 3.7490000000000001e+00

#--split--#
frame_000002
