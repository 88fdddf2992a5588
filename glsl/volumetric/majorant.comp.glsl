// Bakes the majorant grid of the path tracer: for each coarse cell over [-1, 1]^3, the largest
// `density` texel that trilinear filtering can blend anywhere inside the cell (texel centres at
// (i + 0.5) / n, clamp to edge), so sigma_t * majorant bounds sigma_t * density over the cell.
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(cell, uImageSize))) return;
    ivec3 n = textureSize(density, 0);
    // Cell spans [cell, cell + 1] / cells in texture coordinates, i.e. texel space u = x * n - 0.5;
    // linear filtering there reads texels floor(u) .. floor(u) + 1.
    vec3 lo = vec3(cell) / vec3(uImageSize) * vec3(n) - 0.5;
    vec3 hi = vec3(cell + 1) / vec3(uImageSize) * vec3(n) - 0.5;
    ivec3 first = clamp(ivec3(floor(lo)), ivec3(0), n - 1);
    ivec3 last = clamp(ivec3(floor(hi)) + 1, ivec3(0), n - 1);
    float largest = 0.0;
    for (int z = first.z; z <= last.z; ++z)
        for (int y = first.y; y <= last.y; ++y)
            for (int x = first.x; x <= last.x; ++x)
                largest = max(largest, texelFetch(density, ivec3(x, y, z), 0).r);
    // A hair above the bound: filtering weights are rounded on some drivers.
    imageStore(majorant, cell, vec4(largest * 1.001 + 1e-6));
}
