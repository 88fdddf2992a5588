// Test-only: shadow rays straight up (+y) from (x, 0, 0), x = 1.5 * u, toward a sphere of
// radius 0.5 at (0, 2, 0). Writes (x, softShadow, 0, 0).
#include "lib/sdf.glsl"
#include "lib/raymarch.glsl"

float sceneSDF(vec3 p) { return sdSphere(p - vec3(0.0, 2.0, 0.0), 0.5); }

void main() {
    float x = 1.5 * (gl_FragCoord.x - 0.5) / (iResolution.x - 1.0);
    vec3 origin = vec3(x, 0.0, 0.0);
    fragColor = vec4(x, softShadow(origin, vec3(0.0, 1.0, 0.0), 0.01, 10.0, hardness), 0.0, 0.0);
}
