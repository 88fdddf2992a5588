// A crop of the cloud layer's density (march.glsl, cloudDensity with detail, at time iTime) at the
// texel centres of a grid over the box crop_min..crop_max, km: texel (i, j, k) of an (nx, ny, nz)
// target is the point crop_min + ((i, j, k) + 0.5) / (nx, ny, nz) (crop_max - crop_min). Written
// for tools/cloud_crop.py, which renders it as a density grid with density_grid_path and Mitsuba 3.
#include "march.glsl"

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 texel = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(texel, uImageSize))) return;
    vec3 p = crop_min + (vec3(texel) + 0.5) / vec3(uImageSize) * (crop_max - crop_min);
    imageStore(crop, texel, vec4(cloudDensity(p, true)));
}
