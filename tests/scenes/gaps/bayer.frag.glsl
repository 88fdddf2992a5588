// Test program: pixel i (of 16) writes bayerOffset(i) of glsl/volumetric/temporal.glsl as rg.
#include "volumetric/temporal.glsl"

void main() { fragColor = vec4(vec2(bayerOffset(int(gl_FragCoord.x))), 0.0, 1.0); }
