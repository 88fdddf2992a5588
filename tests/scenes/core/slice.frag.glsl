void main() { fragColor = vec4(texture(volume, vec3(vUV, 0.5)).xyz * 0.1, 1.0); }
