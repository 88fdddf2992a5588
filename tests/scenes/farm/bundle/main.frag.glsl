#include "lib/tint.glsl"
void main() {
    vec4 t = texture(tex, vUV);
    fragColor = vec4(tint(t.rgb) * gain, 1.0);
}
