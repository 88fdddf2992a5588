// The green and blue channels of `values` (finite everywhere), so the screen itself has no NaN.
void main() { fragColor = vec4(0.0, texture(iChannel0, vUV).gb, 1.0); }
