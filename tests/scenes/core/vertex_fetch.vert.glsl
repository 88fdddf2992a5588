flat out float vLevel;
void main() {
    vLevel = textureLod(level, vec2(0.5), 0.0).r;
    gl_Position = uProjection * uView * uModel * vec4(in_position, 1.0);
}
