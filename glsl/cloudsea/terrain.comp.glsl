// Terrain height map for the landscape (Fig. 5): ridged fbm of Unity gradient noise, masked by a
// large-scale noise so ranges of peaks stand between open stretches of cloud sea. Baked once.
#include "lib/gradient_noise.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// Musgrave's ridged multifractal: sharp crests where the noise crosses zero; each octave is weighted
// by the previous one, so detail gathers on the ridges and valleys stay smooth. Result about [0, 1].
float ridged_fbm(vec2 p, int octaves) {
    float sum = 0.0;
    float amplitude = 0.5;
    float weight = 1.0;
    for (int o = 0; o < octaves; ++o) {
        float ridge = clamp(1.0 - 1.5 * abs(unity_gradientNoise(p + float(o) * vec2(11.7, 3.1))), 0.0, 1.0);
        ridge *= ridge * weight;
        weight = clamp(ridge * 2.0, 0.0, 1.0);
        sum += ridge * amplitude;
        amplitude *= 0.5;
        p *= 2.0;
    }
    return sum;
}

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, uImageSize.xy))) return;
    vec2 uv = (vec2(texel) + 0.5) / vec2(uImageSize.xy);
    float ranges = smoothstep(0.35, 0.8, unity_gradient_noise_node(uv + vec2(3.7, 1.3), terrain_spread));
    float h = ranges * ridged_fbm(uv * terrain_scale, terrain_octaves);
    imageStore(terrain, texel, vec4(clamp(h, 0.0, 1.0), 0.0, 0.0, 1.0));
}
