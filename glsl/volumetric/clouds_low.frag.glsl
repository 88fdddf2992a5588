// march_mode 1: the fast march of the cloud layer (march.glsl, marchFast) at the resolution of the
// target this pass writes (half the output's); rgb = premultiplied cloud radiance, a = transmittance.
// march_mode 0 leaves it empty (clouds.frag.glsl marches every output pixel itself).
// MARCH_FAST_ONLY: march_mode 0 never marches here, so the paper's march is left out of this program.
#define MARCH_FAST_ONLY 1
#include "march.glsl"

void main() {
    if (march_mode == 0) { fragColor = vec4(0.0, 0.0, 0.0, 1.0); return; }
    float cloud_distance;
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    fragColor = marchCloudLayer(cameraRayOrigin(), rd, rayJitter(gl_FragCoord.xy, 0), cloud_distance);
}
