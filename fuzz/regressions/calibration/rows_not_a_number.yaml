%YAML:1.0
---
image_width: 640
image_height: 480
K_left: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]
D_left: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
K_right: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 501., 0., 321., 0., 501., 241., 0., 0., 1. ]
D_right: !!opencv-matrix
   rows:adaptiveThreshWinSi 1
   cols: 4
   dt: d
   data: [ -0.1, 0.01, 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.005, 0., 0. ]
handeye_left: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1., 0., 0., 0.1, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]
rms_left_px: 0.25
