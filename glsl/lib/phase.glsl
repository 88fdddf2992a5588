// Phase functions (paper sec. 3.1.5). No #version, no main.
// Convention: cos_theta = dot(view ray direction, direction toward the light), so g > 0
// scatters forward (bright when looking toward the sun). Values are per steradian.

const float PHASE_PI = 3.14159265358979;

// Isotropic phase (eq. 10): 1 / (4 pi) per steradian.
float phaseIsotropic() { return 1.0 / (4.0 * PHASE_PI); }

// Henyey-Greenstein phase (eq. 11); g in (-1, 1): <0 back, 0 isotropic, >0 forward scattering.
float phaseHG(float cos_theta, float g) {
    float g2 = g * g;
    float denom = 1.0 + g2 - 2.0 * g * cos_theta;
    return (1.0 - g2) / (4.0 * PHASE_PI * denom * sqrt(denom));
}

// Two HG lobes, forward g_forward and backward g_back, mixed by back_weight in [0, 1]; still integrates to 1.
float phaseDualHG(float cos_theta, float g_forward, float g_back, float back_weight) {
    return mix(phaseHG(cos_theta, g_forward), phaseHG(cos_theta, g_back), back_weight);
}
