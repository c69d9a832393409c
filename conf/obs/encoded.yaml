# Frames through a frozen pretrained encoder (480 floats); networks: MLP 400-300.
kind: encoded
height: 120
width: 160
# The autoencoder checkpoint to encode with.
checkpoint: ???
device: cpu
