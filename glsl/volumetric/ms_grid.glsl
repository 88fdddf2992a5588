// Shared by the multiple-scattering grid passes of density_grid (ms_model = 1): the medium of
// physical.frag.glsl (DENSITY_GRID) in its similarity-reduced form, isotropic, with
// sigma_t' = sigma_t (1 - albedo g) and albedo' = albedo (1 - g) / (1 - albedo g) (the forward peak
// of HG counted as unscattered light). Grids cover [-1, 1]^3 with texel centres at (i + 0.5) / n.
// No main.
#include "lib/common.glsl"
#include "lib/volume.glsl"

const vec3 MS_BOX_MIN = vec3(-1.0), MS_BOX_MAX = vec3(1.0);

float msReducedExtinction(vec3 p) {
    return sigma_t * (1.0 - albedo * g) * max(texture(density, (p - MS_BOX_MIN) / (MS_BOX_MAX - MS_BOX_MIN)).r, 0.0);
}

float msReducedAlbedo() { return albedo * (1.0 - g) / max(1.0 - albedo * g, 1e-6); }

// World position of the centre of texel `cell` of a grid of `size` texels.
vec3 msCellCentre(ivec3 cell, ivec3 size) { return MS_BOX_MIN + (vec3(cell) + 0.5) / vec3(size) * (MS_BOX_MAX - MS_BOX_MIN); }
