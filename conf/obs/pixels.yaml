# Camera frames, HxWx3 uint8 (the paper's resized 120 x 160); networks: PaperCNN.
kind: pixels
height: 120
width: 160
