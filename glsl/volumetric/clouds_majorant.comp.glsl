// Majorant grid of volumetric_clouds_path: for each cell of a grid over the box of the cloud layer
// around the camera (clouds_path_box.glsl), the largest density without detail erosion (an upper
// bound of the density with it, march.glsl) found on a lattice of points over the cell (its faces included),
// times MAJORANT_MARGIN for what falls between the points (the shape noise varies
// over about a texel, 78 m at the default 10 km period). The lattice has as many steps per cell as
// keep them under MAJORANT_SPACING km: 16x4x16 for the flat layer's 1.25 km by 0.31 km cells.
#include "march.glsl"
#include "clouds_path_box.glsl"

#ifndef MAJORANT_MARGIN
#define MAJORANT_MARGIN 1.25
#endif
#ifndef MAJORANT_SPACING
#define MAJORANT_SPACING 0.08
#endif

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(cell, uImageSize))) return;
    vec3 cell_size = (PATH_BOX_MAX - PATH_BOX_MIN) / vec3(uImageSize);
    vec3 lo = PATH_BOX_MIN + vec3(cell) * cell_size;
    ivec3 n = max(ivec3(ceil(cell_size / MAJORANT_SPACING - 1e-3)), ivec3(1));
    float largest = 0.0;
    for (int z = 0; z <= n.z; ++z)
        for (int y = 0; y <= n.y; ++y)
            for (int x = 0; x <= n.x; ++x)
                largest = max(largest, cloudDensity(lo + cell_size * (vec3(x, y, z) / vec3(n)), false));
    imageStore(majorant, cell, vec4(largest > 0.0 ? largest * MAJORANT_MARGIN + 0.02 : 0.0));
}
