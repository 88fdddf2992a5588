// x: height fraction (x + 0.5) / width; y: peak height / weather value (y + 0.5) / height.
// r = shapeAltering(h, peak), g = weatherCoverage(h, peak, global_coverage), b = densityProfile(h, peak, 1.5).
#include "lib/common.glsl"
#include "lib/volume.glsl"

void main() {
    float h = gl_FragCoord.x / iResolution.x;
    float v = gl_FragCoord.y / iResolution.y;
    fragColor = vec4(shapeAltering(h, v), weatherCoverage(h, v, global_coverage), densityProfile(h, v, 1.5), 1.0);
}
