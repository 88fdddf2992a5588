out vec3 vA;
void main() { vA = in_position; gl_Position = vec4(in_position, 1.0); }
