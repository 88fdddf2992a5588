// Writes a function of the texel index that numpy can predict.
layout(local_size_x = 4, local_size_y = 4, local_size_z = 2) in;
void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(p, uImageSize))) return;
    vec3 q = vec3(p);
    imageStore(volume, p, vec4(q.x * 0.5, q.y * q.z, sin(q.x + 2.0 * q.y), float(p.x + 7 * p.y + 13 * p.z)));
}
