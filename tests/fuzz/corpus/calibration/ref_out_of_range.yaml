%YAML:1.0
---
num_cameras: 3
reference_camera: 7
world_frame: triangle
reprojection_rms: 0.
wand_length_rms: 0.
cam0:
   image_width: 640
   image_height: 480
   distortion_model: fisheye
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 7.5610875199999998e+02, 0., 3.2064200000000000e+02, 0.,
          7.5586523999999997e+02, 2.4074500000000000e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 4
      cols: 1
      dt: d
      data: [ 3.8326653306613229e-01, -9.5714178356713431e-01,
          6.3174098196392787e+00, -7.8016783567134276e+00 ]
   R: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ -2.2204460492503131e-16, 1.0000000000000002e+00,
          1.1102230246251565e-16, 2.4253562503633291e-01, 0.,
          -9.7014250014533210e-01, -9.7014250014533210e-01,
          -1.1102230246251565e-16, -2.4253562503633308e-01 ]
   t: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 9.7014250014533188e-01, 6.4271940634628244e+00 ]
   reprojection_rms: 0.
   observations: 0
   position_std: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 0., 0. ]
cam1:
   image_width: 640
   image_height: 480
   distortion_model: fisheye
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 7.5610875199999998e+02, 0., 3.2064200000000000e+02, 0.,
          7.5586523999999997e+02, 2.4074500000000000e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 4
      cols: 1
      dt: d
      data: [ 3.8326653306613229e-01, -9.5714178356713431e-01,
          6.3174098196392787e+00, -7.8016783567134276e+00 ]
   R: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ -8.6602540378443882e-01, -4.9999999999999972e-01,
          -2.7755575615628914e-17, -1.2883132528016611e-01,
          2.2314240099168059e-01, -9.6623493960124629e-01,
          4.8311746980062287e-01, -8.3678400371880224e-01,
          -2.5766265056033233e-01 ]
   t: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 9.6623493960124640e-01, 6.4673325290643415e+00 ]
   reprojection_rms: 0.
   observations: 0
   position_std: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 0., 0. ]
cam2:
   image_width: 640
   image_height: 480
   distortion_model: fisheye
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 7.5610875199999998e+02, 0., 3.2064200000000000e+02, 0.,
          7.5586523999999997e+02, 2.4074500000000000e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 4
      cols: 1
      dt: d
      data: [ 3.8326653306613229e-01, -9.5714178356713431e-01,
          6.3174098196392787e+00, -7.8016783567134276e+00 ]
   R: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 8.6602540378443837e-01, -5.0000000000000044e-01,
          2.7755575615628914e-17, -1.2126781251816662e-01,
          -2.1004201260420152e-01, -9.7014250014533188e-01,
          4.8507125007266638e-01, 8.4016805041680565e-01,
          -2.4253562503633330e-01 ]
   t: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 9.7014250014533188e-01, 6.4271940634628235e+00 ]
   reprojection_rms: 0.
   observations: 0
   position_std: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 0., 0. ]
reprojection_rms_coord: 0.
sigma_px: 0.
num_wand_frames: 0
num_observations: 0
num_partial_observations: 0
wand_length_frames: 0
dijkstra_parent:
   - -1
   - -1
   - -1
num_outliers: 0
components:
   []
