%YAML:1.0
---
num_cameras: 2
reference_camera: 0
world_frame: reference_camera
reprojection_rms: 0.5
num_outliers: 1
outliers: !!opencv-matrix
   rows: 1
   cols: 2
   dt: d
   data: [ 3000000000., 1. ]
