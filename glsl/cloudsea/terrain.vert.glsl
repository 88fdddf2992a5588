// Terrain vertex stage: lifts the plane by the baked ridged-fbm height map.
out vec3 vWorldPos;
out vec2 vUV;

void main() {
    float h = textureLod(terrain, in_uv, 0.0).r;
    vec3 position = in_position + vec3(0.0, terrain_base + terrain_height * h, 0.0);
    vec4 world = uModel * vec4(position, 1.0);
    vWorldPos = world.xyz;
    vUV = in_uv;
    gl_Position = uProjection * uView * world;
}
