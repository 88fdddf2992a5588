// Transmittance look-up table (Hillaire 2020 sec. 4; Bruneton's (r, mu) mapping, atmosphere.glsl):
// texel (x, y) = transmittance from radius r up to the top of the atmosphere along cos-zenith mu,
// for rays that do not hit the ground. 100 midpoint steps per texel (0.1 % near the horizon). Baked once.
#include "atmosphere.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, uImageSize.xy))) return;
    vec2 rmu = transmittanceRMu((vec2(texel) + 0.5) / vec2(uImageSize.xy));
    imageStore(transmittance, texel, vec4(exp(-opticalDepthToTop(rmu.x, rmu.y, 100)), 1.0));
}
