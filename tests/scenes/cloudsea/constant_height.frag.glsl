void main() { fragColor = vec4(test_height, 0.0, 0.0, 1.0); }
