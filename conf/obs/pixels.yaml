# Camera frames, HxWx3 uint8 (the paper's resized 120 x 160); networks: PaperCNN.
kind: pixels
height: 120
width: 160
# The last k frames side by side in the channels (HxWx3k; the replay stores k times the bytes).
frame_stack: 1
