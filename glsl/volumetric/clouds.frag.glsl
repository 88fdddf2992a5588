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
// clouds_low at uv through a Catmull-Rom filter over its 4x4 nearest texels, in 5 bilinear taps: the
// 9-tap form (the inner 2x2 weights merged into one tap per row and column) without its 4 corner
// taps, whose weights are products of the two negative lobes (at most 1/64 together), the rest
// renormalised (Jimenez's 5-tap bicubic, "Filmic SMAA", SIGGRAPH 2016). Clamped to the range of the
// taps so its negative lobes cannot ring at cloud edges (and an even region, a clear sky, keeps its
// exact value). The same PSNR against the path-traced clouds as the 9 taps (28.95 dB) for 4 fewer
// fetches per pixel.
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
    // textureLod: texture() in a fragment shader has llvmpipe work out a level of detail per fetch
    // (of a texture with one level): 4 % of the frame.
    vec4 t10 = textureLod(clouds_low, vec2(a1.x, a0.y), 0.0);
    vec4 t01 = textureLod(clouds_low, vec2(a0.x, a1.y), 0.0);
    vec4 t11 = textureLod(clouds_low, vec2(a1.x, a1.y), 0.0);
    vec4 t21 = textureLod(clouds_low, vec2(a2.x, a1.y), 0.0);
    vec4 t12 = textureLod(clouds_low, vec2(a1.x, a2.y), 0.0);
    float c10 = w12.x * w0.y, c01 = w0.x * w12.y, c11 = w12.x * w12.y, c21 = w3.x * w12.y, c12 = w12.x * w3.y;
    vec4 sum = (t10 * c10 + t01 * c01 + t11 * c11 + t21 * c21 + t12 * c12) / (c10 + c01 + c11 + c21 + c12);
    vec4 lo = min(min(t10, t01), min(min(t11, t21), t12)), hi = max(max(t10, t01), max(max(t11, t21), t12));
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
