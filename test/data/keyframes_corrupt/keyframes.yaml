rate: 1.5
keyframes:
  - {index: 0, file: kf_0000.png, stamp: 1.0}
