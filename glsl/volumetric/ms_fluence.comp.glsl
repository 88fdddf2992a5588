// density_grid, ms_model = 1, step 2: fluence of multiply scattered light per unit sun irradiance at
// every texel of `ms_fluence`, after Hillaire 2020's multiple-scattering LUT, in 3D: in the reduced,
// isotropic medium (ms_grid.glsl), march 64 directions (a Fibonacci sphere) from the texel to the box
// and sum, per direction, what once-scattered sunlight reaches the texel (L2) and what fraction of
// isotropic light scattered around the texel comes back (f); all higher orders are the geometric
// series: fluence = L2 / (1 - f). Skipped when ms_model != 1.
#include "ms_grid.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

const int MS_DIRECTIONS = 64;
const int MS_STEPS = 24;

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (ms_model != 1 || any(greaterThanEqual(cell, uImageSize))) return;
    vec3 p = msCellCentre(cell, uImageSize);
    float reduced_albedo = msReducedAlbedo();
    float once = 0.0, transfer = 0.0;
    for (int k = 0; k < MS_DIRECTIONS; ++k) {
        // Fibonacci sphere: equal solid angle 4 pi / MS_DIRECTIONS per direction.
        float z = 1.0 - (2.0 * float(k) + 1.0) / float(MS_DIRECTIONS);
        float phi = 2.39996323 * float(k);
        vec3 d = vec3(sqrt(max(0.0, 1.0 - z * z)) * vec2(cos(phi), sin(phi)), z);
        float dt = distanceToBoxExit(p, d, MS_BOX_MIN, MS_BOX_MAX) / float(MS_STEPS);
        float transmittance = 1.0;
        for (int j = 0; j < MS_STEPS; ++j) {
            vec3 q = p + d * ((float(j) + 0.5) * dt);
            float step_transmittance = exp(-msReducedExtinction(q) * dt);
            // exact per step: T * albedo' * (1 - exp(-sigma_t' dt)) of the light scattered isotropically
            float scattered = transmittance * reduced_albedo * (1.0 - step_transmittance);
            vec3 uvw = (q - MS_BOX_MIN) / (MS_BOX_MAX - MS_BOX_MIN);
            once += scattered * texture(ms_sun, uvw).r;
            transfer += scattered;
            transmittance *= step_transmittance;
        }
    }
    // 4 pi / MS_DIRECTIONS solid angle per direction times the isotropic phase 1 / (4 pi).
    once /= float(MS_DIRECTIONS);
    transfer /= float(MS_DIRECTIONS);
    imageStore(ms_fluence, cell, vec4(once / max(1.0 - transfer, 1e-3)));
}
