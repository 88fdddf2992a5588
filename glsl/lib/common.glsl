// Small helpers shared by every technique. No #version, no main.

// Clamp to [0, 1] (HLSL's saturate, the paper's SAT).
float saturate(float x) { return clamp(x, 0.0, 1.0); }
vec3 saturate(vec3 x) { return clamp(x, 0.0, 1.0); }

// The paper's remap R(x, a, b, c, d): maps [a, b] linearly onto [c, d] (not clamped).
float remap(float x, float a, float b, float c, float d) {
    return c + (x - a) * (d - c) / (b - a);
}

// Integer hash (lowbias32, Chris Wellons): uint -> uint, well mixed.
uint hash_u32(uint x) {
    x ^= x >> 16; x *= 0x7feb352dU;
    x ^= x >> 15; x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

// Uniform float in [0, 1) from an unsigned integer.
float hash_to_unit(uint x) { return float(hash_u32(x) >> 8) * (1.0 / 16777216.0); }
