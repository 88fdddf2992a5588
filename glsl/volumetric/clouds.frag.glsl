// Ray-marched cloud layer under a sky (paper sec. 3.2-3.3, Figs. 16-18); density, lighting and both
// march modes are in march.glsl. Writes linear radiance: rgb = clouds composited over the sky,
// a = view transmittance through clouds.
// Two passes of the scene compile this file (only_if picks one by march_mode):
// - with MARCH_FIXED_ONLY (march_mode 0): the paper's fixed-step march at every pixel;
// - without (march_mode 1): clouds_low, marched at half resolution (clouds_low.frag.glsl), upsampled
//   through a Catmull-Rom filter, with the sky added per pixel so the sun disc and the horizon stay
//   sharp. No march is compiled in: llvmpipe runs a branch that no pixel takes under a mask, loop
//   body included, which cost this pass 9 of its 23 ms at 640x360.
#include "march.glsl"

#ifndef MARCH_FIXED_ONLY
// clouds_low at uv through a Catmull-Rom filter over its 4x4 nearest texels, in 9 bilinear taps (the
// inner 2x2 weights merged into one tap per row and column), clamped to the range of the taps so its
// negative lobes cannot ring at cloud edges (and an even region, a clear sky, keeps its exact value).
vec4 upsampleCatmullRom(vec2 uv) {
    vec2 size = vec2(textureSize(clouds_low, 0));
    vec2 texel = uv * size;
    vec2 centre = floor(texel - 0.5) + 0.5;  // the texel centre at or below-left of uv
    vec2 f = texel - centre;
    vec2 w0 = f * (-0.5 + f * (1.0 - 0.5 * f));
    vec2 w1 = 1.0 + f * f * (-2.5 + 1.5 * f);
    vec2 w2 = f * (0.5 + f * (2.0 - 1.5 * f));
    vec2 w3 = f * f * (-0.5 + 0.5 * f);
    vec2 w12 = w1 + w2;
    vec2 a0 = (centre - 1.0) / size, a1 = (centre + w2 / w12) / size, a2 = (centre + 2.0) / size;
    vec4 t00 = texture(clouds_low, vec2(a0.x, a0.y)), t10 = texture(clouds_low, vec2(a1.x, a0.y));
    vec4 t20 = texture(clouds_low, vec2(a2.x, a0.y)), t01 = texture(clouds_low, vec2(a0.x, a1.y));
    vec4 t11 = texture(clouds_low, vec2(a1.x, a1.y)), t21 = texture(clouds_low, vec2(a2.x, a1.y));
    vec4 t02 = texture(clouds_low, vec2(a0.x, a2.y)), t12 = texture(clouds_low, vec2(a1.x, a2.y));
    vec4 t22 = texture(clouds_low, vec2(a2.x, a2.y));
    vec4 sum = (t00 * w0.x + t10 * w12.x + t20 * w3.x) * w0.y + (t01 * w0.x + t11 * w12.x + t21 * w3.x) * w12.y
               + (t02 * w0.x + t12 * w12.x + t22 * w3.x) * w3.y;
    vec4 lo = min(min(min(t00, t10), min(t20, t01)), min(min(t11, t21), min(min(t02, t12), t22)));
    vec4 hi = max(max(max(t00, t10), max(t20, t01)), max(max(t11, t21), max(max(t02, t12), t22)));
    return clamp(sum, lo, hi);
}
#endif

void main() {
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
#ifdef MARCH_FIXED_ONLY
    float cloud_distance;
    vec4 clouds = marchCloudLayer(cameraRayOrigin(), rd, rayJitter(gl_FragCoord.xy, 0), cloud_distance);
#else
    // A Catmull-Rom filter: 0.05 dB closer to the path-traced clouds than one bilinear tap, which
    // was 0.25 dB closer than a tent over 4x4 texels (tools/cloud_reference.py); the sharper the
    // filter, the more of the erosion detail survives.
    vec4 clouds = upsampleCatmullRom(gl_FragCoord.xy / iResolution.xy);
#endif
    fragColor = vec4(composeOverSky(clouds, rd), clouds.a);
}
