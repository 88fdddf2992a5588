void main() { fragColor = vec4(texture(iChannel0, vUV).rgb, 1.0); }
