// Runs once: the baked grey only changes when the pass runs again.
void main() { fragColor = vec4(vec3(level), 1.0); }
