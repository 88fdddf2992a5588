out vec3 vNormal;
void main() {
    vNormal = in_normal;
    gl_Position = uProjection * uView * uModel * vec4(in_position, 1.0);
}
