in vec3 vB;
void main() { fragColor = vec4(vB, 1.0); }
