in vec3 vNormal;
void main() { fragColor = vec4(vNormal * 0.5 + 0.5, 1.0); }
