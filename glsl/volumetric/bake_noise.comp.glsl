// Bakes tileable cloud noise into a 3D RGBA target (paper sec. 3.2.1, Fig. 15), one texel per invocation.
// The target is named by the pass (`writes`); this program writes the image NOISE_TARGET.
// SHAPE: R = Perlin-Worley, G/B/A = Worley fbm at BASE_CELLS, 2x, 4x cells (the shape texture).
// else:  R/G/B/A = Worley fbm at BASE_CELLS, 2x, 4x, 8x cells (the detail texture).
// PERIODS > 1 repeats the noise that many times across the texture (used by the tiling test).
#include "lib/common.glsl"
#include "lib/worley.glsl"

#ifndef NOISE_TARGET
#define NOISE_TARGET shape
#endif
#ifndef BASE_CELLS
#define BASE_CELLS 4
#endif
#ifndef PERIODS
#define PERIODS 1
#endif

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 texel = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(texel, uImageSize))) return;
    vec3 p = (vec3(texel) + 0.5) / vec3(uImageSize) * float(PERIODS);
    // Each channel and octave gets its own feature points: salt = seed * 64 + channel * 8 + octave.
    uint salt = uint(seed) * 64u;
    vec4 noise;
#ifdef SHAPE
    float perlin = perlinFbm01(p, BASE_CELLS, 4, salt + 32u);
    noise.r = perlinWorley(perlin, worleyFbm(p, BASE_CELLS, salt + 0u));
    noise.g = worleyFbm(p, BASE_CELLS, salt + 8u);
    noise.b = worleyFbm(p, 2 * BASE_CELLS, salt + 16u);
    noise.a = worleyFbm(p, 4 * BASE_CELLS, salt + 24u);
#else
    noise.r = worleyFbm(p, BASE_CELLS, salt + 0u);
    noise.g = worleyFbm(p, 2 * BASE_CELLS, salt + 8u);
    noise.b = worleyFbm(p, 4 * BASE_CELLS, salt + 16u);
    noise.a = worleyFbm(p, 8 * BASE_CELLS, salt + 24u);
#endif
    imageStore(NOISE_TARGET, texel, noise);
}
