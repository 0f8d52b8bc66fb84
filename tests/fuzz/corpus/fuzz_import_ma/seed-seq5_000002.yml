%YAML:1.0
---
annotation:
   filename: "seq5_000002.png"
   size:
      width: 960
      height: 540
   object:
      -
         name: walking_frame
         bndbox:
            xmin: 113
            ymin: 1
            xmax: 291
            ymax: 398
            depth: 3.3919999999999999e+00
      -
         name: wheelchair
         bndbox:
            xmin: 410
            ymin: 164
            xmax: 536
            ymax: 445
            depth: 1.6759999999999999e+00
      -
         name: push_wheelchair
         bndbox:
            xmin: 813
            ymin: 165
            xmax: 953
            ymax: 477
            depth: -1

#--split--#
seq1_000000
