// density_grid, ms_model = 1 and 2, step 1: transmittance toward the sun in the reduced medium
// (ms_grid.glsl) at every texel of `ms_sun`, 48 midpoint steps to the box. Skipped when ms_model = 0.
#include "ms_grid.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (ms_model == 0 || any(greaterThanEqual(cell, uImageSize))) return;
    vec3 p = msCellCentre(cell, uImageSize), sun = normalize(sun_dir);
    float dt = distanceToBoxExit(p, sun, MS_BOX_MIN, MS_BOX_MAX) / 48.0;
    float depth = 0.0;
    for (int i = 0; i < 48; ++i) depth += msReducedExtinction(p + sun * ((float(i) + 0.5) * dt)) * dt;
    imageStore(ms_sun, cell, vec4(sun_shadow ? exp(-depth) : 1.0));
}
