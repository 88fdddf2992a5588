// Farm test: a volume baked from the table (a bake from a bake).
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(p, uImageSize))) return;
    vec4 t = texelFetch(table, ivec2(p.x * 2, p.y), 0);
    imageStore(volume, p, vec4(t.x, t.y, t.z * float(p.z + 1) * 0.25, 1.0));
}
