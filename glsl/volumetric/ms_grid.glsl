// Shared by the multiple-scattering grid passes of density_grid (ms_model = 1 and 2): the medium of
// physical.frag.glsl (DENSITY_GRID) in its similarity-reduced form, with the fraction f of the
// scattering in HG's forward peak counted as unscattered light: sigma_t' = sigma_t (1 - albedo f),
// albedo' = albedo (1 - f) / (1 - albedo f) and a remainder of asymmetry g' = (g - f) / (1 - f);
// ms_model 1 takes f = g (isotropic remainder), ms_model 2 delta-Eddington's f = g^2.
// Grids cover [-1, 1]^3 with texel centres at (i + 0.5) / n.
// No main.
#include "lib/common.glsl"
#include "lib/volume.glsl"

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

// World position of the centre of texel `cell` of a grid of `size` texels.
vec3 msCellCentre(ivec3 cell, ivec3 size) { return MS_BOX_MIN + (vec3(cell) + 0.5) / vec3(size) * (MS_BOX_MAX - MS_BOX_MIN); }
