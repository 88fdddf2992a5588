// Each channel is one parameter, so a screenshot reads the uniforms back.
void main() {
    vec3 colour = vec3(level, tint.g, float(count) / 10.0);
    fragColor = vec4(lit ? colour : vec3(0.0), 1.0);
}
