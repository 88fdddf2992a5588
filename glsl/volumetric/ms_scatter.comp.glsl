// density_grid, ms_model = 2: one order of the multiply scattered light field, by source iteration in
// the delta-Eddington-reduced medium of ms_grid.glsl (sigma_t', albedo'; the remainder phases below). For
// every texel of MS_OUT, 64 directions (a Fibonacci sphere) are marched to the box (24 steps each,
// stopping below transmittance 1e-4); what the medium along them scatters toward the texel is summed
// into the fluence (r) and the flux vector (gba: the direction the light travels, weighted by its
// radiance), per unit sun irradiance.
// MS_FIRST: the source is the reduced sun (ms_sun) scattered by the remainder of HG(g) itself, its
// forward peak cut off flat (msFirstOrderCap in ms_grid.glsl). Otherwise the order before (texture
// MS_PREV) as an HG lobe about its flux, scattered by HG(g') (the HG closure needs an HG remainder).
// Skipped when ms_model != 2.
#include "ms_grid.glsl"
#include "lib/phase.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

const int MS_DIRECTIONS = 64;
const int MS_STEPS = 24;

// Direction k of MS_DIRECTIONS on a Fibonacci sphere: equal solid angle 4 pi / MS_DIRECTIONS each.
vec3 msDirection(int k) {
    float z = 1.0 - (2.0 * float(k) + 1.0) / float(MS_DIRECTIONS);
    float phi = 2.39996323 * float(k);
    return vec3(sqrt(max(0.0, 1.0 - z * z)) * vec2(cos(phi), sin(phi)), z);
}

// What the medium at uvw scatters toward -d (toward the texel marched from along d), per unit sigma_s'.
// lobe: MS_FIRST, the cut of the remainder (msFirstOrderCap); otherwise the reduced asymmetry g'.
float msSource(vec3 uvw, vec3 d, float lobe) {
#ifdef MS_FIRST
    // the sun scattered by what HG(g) leaves when its forward peak (mass f, in ms_sun) is cut off flat
    return texture(ms_sun, uvw).r * min(phaseHG(dot(d, normalize(sun_dir)), g), lobe) / max(1.0 - msPeak(), 1e-6);
#else
    // the order before as a lobe: fluence r times an HG lobe of mean cosine |flux| / fluence about the
    // flux direction, scattered by the reduced HG phase (HG lobes convolve to HG(g1 g2))
    vec4 field = texture(MS_PREV, uvw);
    float flux = length(field.gba);
    if (field.r <= 0.0 || flux <= 0.0) return field.r * phaseIsotropic();
    float mean_cos = min(flux / field.r, 0.95);
    return field.r * phaseHG(-dot(d, field.gba / flux), lobe * mean_cos);
#endif
}

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (ms_model != 2 || any(greaterThanEqual(cell, uImageSize))) return;
    vec3 p = msCellCentre(cell, uImageSize);
    float reduced_albedo = msReducedAlbedo();
#ifdef MS_FIRST
    float lobe = msFirstOrderCap();
#else
    float lobe = msReducedG();
#endif
    float fluence = 0.0;
    vec3 flux = vec3(0.0);
    for (int k = 0; k < MS_DIRECTIONS; ++k) {
        vec3 d = msDirection(k);
        float dt = distanceToBoxExit(p, d, MS_BOX_MIN, MS_BOX_MAX) / float(MS_STEPS);
        float transmittance = 1.0, radiance = 0.0;
        for (int j = 0; j < MS_STEPS; ++j) {
            vec3 q = p + d * ((float(j) + 0.5) * dt);
            float step_transmittance = exp(-msReducedExtinction(q) * dt);
            // exact per step: T * albedo' * (1 - exp(-sigma_t' dt)) of the source scattered isotropically
            radiance += transmittance * reduced_albedo * (1.0 - step_transmittance) * msSource((q - MS_BOX_MIN) / (MS_BOX_MAX - MS_BOX_MIN), d, lobe);
            transmittance *= step_transmittance;
            if (transmittance < 1e-4) break;
        }
        fluence += radiance;
        flux -= d * radiance;  // the light arriving from d travels along -d
    }
    // 4 pi / MS_DIRECTIONS solid angle per direction (the phase is in msSource)
    imageStore(MS_OUT, cell, vec4(fluence, flux) * (4.0 * PHASE_PI / float(MS_DIRECTIONS)));
}
