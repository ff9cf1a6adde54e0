# no key-frames
rate: 1.5
keyframes: []
