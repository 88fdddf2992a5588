"""The output layer: pixels in, files out.

PNG (8 or 16 bits; `png` encodes from raw bytes without numpy), EXR, .npy, frame sequences and
animations (`files`), MP4 and raw frames on standard output and the sink that sends each frame of
a clip where its output wants it (`video`), audio muxing (`audio`). Every file is written
atomically. It imports only `shaderlab.base`; it never drives a lab.
"""
