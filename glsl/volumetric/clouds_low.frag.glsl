// march_mode 1: the fast march of the cloud layer (march.glsl, marchFast) at the resolution of the
// target this pass writes (half the output's); rgb = premultiplied cloud radiance, a = transmittance.
// The scene runs this pass only with march_mode 1 (only_if); MARCH_FAST_ONLY leaves the paper's march
// out of the program.
#define MARCH_FAST_ONLY 1
#include "march.glsl"

void main() {
    float cloud_distance;
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    fragColor = marchCloudLayer(cameraRayOrigin(), rd, rayJitter(gl_FragCoord.xy, 0), cloud_distance);
}
