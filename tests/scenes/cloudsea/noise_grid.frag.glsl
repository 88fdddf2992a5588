// r: unity_gradientNoise(p); g: the node at uv = p / 3 with scale 3; b: five octaves at uv = p / 20;
// a: x of the lattice gradient at floor(p). p = (fragCoord - 32) * spacing + origin.
#include "lib/gradient_noise.glsl"

void main() {
    vec2 p = (gl_FragCoord.xy - vec2(32.0)) * spacing + origin;
    fragColor = vec4(unity_gradientNoise(p),
                     unity_gradient_noise_node(p / 3.0, 3.0),
                     unity_gradient_noise_octaves(p / 20.0, 4.0, 5, 2.0, 0.5, vec2(0.25, -0.125)),
                     unity_gradientNoise_dir(floor(p)).x);
}
