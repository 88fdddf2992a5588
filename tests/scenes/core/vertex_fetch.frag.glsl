flat in float vLevel;
void main() { fragColor = vec4(vLevel / 8.0, textureLod(level, vec2(0.25), 0.0).r / 8.0, 0.0, 1.0); }
