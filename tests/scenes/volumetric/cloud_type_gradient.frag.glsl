// Test program: Schneider's cloud-type gradient (lib/volume.glsl) on a grid.
// x: height fraction h = -0.1 + 1.2 (x + 0.5) / width (a little outside the layer on both sides);
// y: cloud type t = (y + 0.5 - 0.5) / (height - 1), so the first row is t = 0 and the last t = 1.
// r = cloudTypeGradient(h, t), g = cloudTypeGradient(h, 2 t - 0.5) (types outside [0, 1] clamp).
#include "lib/common.glsl"
#include "lib/volume.glsl"

void main() {
    float h = -0.1 + 1.2 * gl_FragCoord.x / iResolution.x;
    float t = (gl_FragCoord.y - 0.5) / (iResolution.y - 1.0);
    fragColor = vec4(cloudTypeGradient(h, t), cloudTypeGradient(h, 2.0 * t - 0.5), 0.0, 1.0);
}
