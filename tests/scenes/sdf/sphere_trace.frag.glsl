// Test-only: sphere trace one sphere; x: hit distance or -1, yzw: tetrahedron normal (0 on a miss).
#include "lib/camera.glsl"
#include "lib/sdf.glsl"
#include "lib/raymarch.glsl"

float sceneSDF(vec3 p) { return sdSphere(p - centre, radius); }

void main() {
    vec3 ro = cameraRayOrigin();
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    float t = sphereTrace(ro, rd, 50.0, 256, 1e-4);
    vec3 n = t > 0.0 ? tetrahedronNormal(ro + rd * t, 1e-3) : vec3(0.0);
    fragColor = vec4(t, n);
}
