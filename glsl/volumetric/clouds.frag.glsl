// Ray-marched cloud layer under a sky (paper sec. 3.2-3.3, Figs. 16-18); density, lighting and both
// march modes are in march.glsl. Writes linear radiance: rgb = clouds composited over the sky,
// a = view transmittance through clouds.
// march_mode 0 marches every pixel here (the paper's fixed-step march). march_mode 1 marched the
// clouds at half resolution into `clouds_low` (clouds_low.frag.glsl); this pass upsamples them
// (bilinear) and adds the sky per pixel, so the sun
// disc and the horizon stay sharp.
#include "march.glsl"

void main() {
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec4 clouds;
    if (march_mode == 0) {
        float cloud_distance;
        clouds = marchCloudLayer(cameraRayOrigin(), rd, rayJitter(gl_FragCoord.xy, 0), cloud_distance);
    } else {
        // One bilinear tap: the half-resolution march's texels blend over 2x2 output pixels (a tent over
        // 4x4 low-res texels, as before, blurred the erosion detail away: 0.3 dB lower against the
        // path-traced reference, tools/cloud_reference.py).
        clouds = texture(clouds_low, gl_FragCoord.xy / iResolution.xy);
    }
    fragColor = vec4(composeOverSky(clouds, rd), clouds.a);
}
