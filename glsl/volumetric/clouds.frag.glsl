// Ray-marched cloud layer under a sky (paper sec. 3.2-3.3, Figs. 16-18); density, lighting and both
// march modes are in march.glsl. Writes linear radiance: rgb = clouds composited over the sky,
// a = view transmittance through clouds.
// march_mode 0 marches every pixel here (the paper's fixed-step march). march_mode 1 marched the
// clouds at half resolution into `clouds_low` (clouds_low.frag.glsl); this pass upsamples them
// (a small tent filter, which also averages jittered marches) and adds the sky per pixel, so the sun
// disc and the horizon stay sharp.
#include "march.glsl"

void main() {
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec4 clouds;
    if (march_mode == 0) {
        float cloud_distance;
        clouds = marchCloudLayer(cameraRayOrigin(), rd, rayJitter(gl_FragCoord.xy, 0), cloud_distance);
    } else {
        // Four bilinear taps half a low-res texel apart: a tent over 4x4 low-res texels that
        // averages away the jitter's pattern (the clouds are soft; the sky stays sharp).
        vec2 uv = gl_FragCoord.xy / iResolution.xy, half_texel = 0.5 / vec2(textureSize(clouds_low, 0));
        clouds = 0.25 * (texture(clouds_low, uv + half_texel * vec2(-1.0, -1.0))
                       + texture(clouds_low, uv + half_texel * vec2(1.0, -1.0))
                       + texture(clouds_low, uv + half_texel * vec2(-1.0, 1.0))
                       + texture(clouds_low, uv + half_texel * vec2(1.0, 1.0)));
    }
    fragColor = vec4(composeOverSky(clouds, rd), clouds.a);
}
