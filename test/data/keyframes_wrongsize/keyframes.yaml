# 80x60 key-frames for a 160x120 camera
rate: 1.5
keyframes:
  - {index: 0, file: kf_0000.png, stamp: 1.0}
  - {index: 1, file: kf_0001.png, stamp: 1.7}
