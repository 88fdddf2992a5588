// Gradient noise with the exact definition of Unity Shader Graph's Gradient Noise node
// (unity_gradientNoise_dir / unity_gradientNoise / Unity_GradientNoise_float), plus octave layering.
// No #version, no main.

// HLSL's x % y (fmod: the result has the sign of x, unlike GLSL mod); y > 0. On the integer lattice
// points the hash sees, GLSL mod would give the same gradients ((34x + 1) x is never negative for an
// integer x, and the polynomial commutes with the modulus); fmod follows the node's definition literally.
// The two corrections make it exact for integer-valued x, where x / y may be rounded across a whole number.
float unity_fmod(float x, float y) {
    float r = x - y * trunc(x / y);
    if (abs(r) >= y) r -= sign(x) * y;
    if (r != 0.0 && sign(r) != sign(x)) r += sign(x) * y;
    return r;
}

// Component-wise unity_fmod.
vec2 unity_fmod(vec2 x, float y) { return vec2(unity_fmod(x.x, y), unity_fmod(x.y, y)); }

// Pseudo-random unit gradient for the lattice point p (integer-valued), Unity's permutation polynomial.
vec2 unity_gradientNoise_dir(vec2 p) {
    p = unity_fmod(p, 289.0);
    float x = unity_fmod((34.0 * p.x + 1.0) * p.x, 289.0) + p.y;
    x = unity_fmod((34.0 * x + 1.0) * x, 289.0);
    x = fract(x / 41.0) * 2.0 - 1.0;
    return normalize(vec2(x - floor(x + 0.5), abs(x) - 0.5));
}

// Perlin gradient noise at p (lattice spacing 1), quintic fade; about [-0.7, 0.7], 0 on lattice points.
float unity_gradientNoise(vec2 p) {
    vec2 ip = floor(p);
    vec2 fp = fract(p);
    float d00 = dot(unity_gradientNoise_dir(ip), fp);
    float d01 = dot(unity_gradientNoise_dir(ip + vec2(0.0, 1.0)), fp - vec2(0.0, 1.0));
    float d10 = dot(unity_gradientNoise_dir(ip + vec2(1.0, 0.0)), fp - vec2(1.0, 0.0));
    float d11 = dot(unity_gradientNoise_dir(ip + vec2(1.0, 1.0)), fp - vec2(1.0, 1.0));
    fp = fp * fp * fp * (fp * (fp * 6.0 - 15.0) + 10.0);
    return mix(mix(d00, d01, fp.y), mix(d10, d11, fp.y), fp.x);
}

// The Shader Graph node: uv in texture units, scale = lattice cells per uv unit; output centred on 0.5.
float unity_gradient_noise_node(vec2 uv, float scale) { return unity_gradientNoise(uv * scale) + 0.5; }

// Octave o is the node at scale * lacunarity^o, weight gain^o, moved by drift * (1 + o / 2) uv units
// (finer octaves drift faster, like wind-torn detail) and by a fixed per-octave shift that keeps their
// zero lattice points apart; the weighted mean keeps the result centred on 0.5 for any octave count.
float unity_gradient_noise_octaves(vec2 uv, float scale, int octaves, float lacunarity, float gain, vec2 drift) {
    float total = 0.0;
    float weight_sum = 0.0;
    float weight = 1.0;
    float frequency = scale;
    for (int o = 0; o < octaves; ++o) {
        vec2 shift = float(o) * vec2(17.31, 5.79);
        total += weight * unity_gradient_noise_node(uv + drift * (1.0 + 0.5 * float(o)) + shift / frequency, frequency);
        weight_sum += weight;
        weight *= gain;
        frequency *= lacunarity;
    }
    return total / max(weight_sum, 1e-6);
}
