# no stamps: the yaw feed-forward cannot be computed
rate: 1.5
keyframes:
  - {index: 0, file: kf_0000.png}
  - {index: 1, file: kf_0001.png}
