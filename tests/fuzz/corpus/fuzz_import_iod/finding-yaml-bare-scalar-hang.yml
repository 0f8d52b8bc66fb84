%YAML:1.0
%YAMframe_000001906
            ymax:4
9 5  -
annotation:
   filename: "frame_000000.pntation:
 g "