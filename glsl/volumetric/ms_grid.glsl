// Shared by the multiple-scattering grid passes of density_grid (ms_model = 1 and 2): the medium of
// physical.frag.glsl (DENSITY_GRID) in its similarity-reduced form, with the fraction f of the
// scattering in HG's forward peak counted as unscattered light: sigma_t' = sigma_t (1 - albedo f),
// albedo' = albedo (1 - f) / (1 - albedo f) and a remainder of asymmetry g' = (g - f) / (1 - f);
// ms_model 1 takes f = g (isotropic remainder), ms_model 2 delta-Eddington's f = g^2 (and for its first
// order HG(g) with the peak cut off instead of HG(g'): msFirstOrderCap).
// Grids cover [-1, 1]^3 with texel centres at (i + 0.5) / n.
// No main.
#include "lib/common.glsl"
#include "lib/volume.glsl"
#include "lib/phase.glsl"

const vec3 MS_BOX_MIN = vec3(-1.0), MS_BOX_MAX = vec3(1.0);

// Fraction f of the scattering counted as unscattered (the forward peak): ms_model 1 takes f = g (an
// isotropic remainder), ms_model 2 delta-Eddington's f = g^2 (a remainder of asymmetry msReducedG()),
// none for g <= 0 (no forward peak).
float msPeak() { return ms_model == 2 ? max(g, 0.0) * max(g, 0.0) : g; }

float msReducedExtinction(vec3 p) {
    return sigma_t * (1.0 - albedo * msPeak()) * max(texture(density, (p - MS_BOX_MIN) / (MS_BOX_MAX - MS_BOX_MIN)).r, 0.0);
}

float msReducedAlbedo() { return albedo * (1.0 - msPeak()) / max(1.0 - albedo * msPeak(), 1e-6); }

float msReducedG() { return clamp((g - msPeak()) / max(1.0 - msPeak(), 1e-6), -0.95, 0.95); }

// The remainder phase of the first order (ms_model 2): HG(g) with its forward peak cut off flat, the
// cut at the cosine mu_c where the cut-off mass is f: (1 - f) R = min(HG(cos, g), HG(mu_c, g)), so
// f peak + (1 - f) R is HG(g) exactly (HG(g') instead keeps only the first moment and scatters 1.6x too
// much straight back at g = 0.8). Returns HG(mu_c, g), found by bisection: the mass above the cut,
// (1 - g^2) / (2 g) (1 / (1 - g) - 1 / sqrt(1 + g^2 - 2 g mu_c)) - 2 pi (1 - mu_c) HG(mu_c, g), falls as
// mu_c rises. f = 0: no cut.
float msFirstOrderCap() {
    float f = msPeak();
    if (f <= 0.0 || g <= 0.0) return 1e30;
    float low = -1.0, high = 1.0;
    for (int i = 0; i < 30; ++i) {
        float mu = 0.5 * (low + high);
        float mass = (1.0 - g * g) / (2.0 * g) * (1.0 / (1.0 - g) - 1.0 / sqrt(1.0 + g * g - 2.0 * g * mu))
                   - 2.0 * PHASE_PI * (1.0 - mu) * phaseHG(mu, g);
        if (mass > f) low = mu; else high = mu;
    }
    return phaseHG(0.5 * (low + high), g);
}

// World position of the centre of texel `cell` of a grid of `size` texels.
vec3 msCellCentre(ivec3 cell, ivec3 size) { return MS_BOX_MIN + (vec3(cell) + 0.5) / vec3(size) * (MS_BOX_MAX - MS_BOX_MIN); }
