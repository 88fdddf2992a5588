// The plane slides along +x by 1.5 units per second of iTime.
out vec3 vNormal;
void main() {
    vNormal = in_normal;
    gl_Position = uProjection * uView * uModel * vec4(in_position + vec3(1.5 * iTime, 0.0, 0.0), 1.0);
}
