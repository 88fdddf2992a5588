// march_mode 1, before the half-resolution march: where cloud is along each view ray of a target at
// a quarter of the output's resolution (march.glsl, cloudSpan): rg = the first and last distance, km,
// at which the fast march's long steps meet density (r > g where they meet none). The march
// (clouds_low.frag.glsl with FAST_SPAN) skips the empty space before and after it.
#define MARCH_FAST_ONLY 1
#include "march.glsl"

void main() { fragColor = vec4(cloudSpan(cameraRayOrigin(), cameraRayDir(gl_FragCoord.xy)), 0.0, 0.0); }
