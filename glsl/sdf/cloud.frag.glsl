// Fig. 9 left: a cartoon cloud of smooth-min blended spheres with wrapped diffuse light, soft
// self shadows and a rim light where the view ray grazes the surface (paper sec. 2.3).
// With MOVING defined (phantom_cloud) the spheres wander with `motion`, `speed` and `seed`.
#include "lib/camera.glsl"
#include "cloud_shape.glsl"
#include "lib/raymarch.glsl"

float sceneSDF(vec3 p) {
#ifdef MOVING
    return cloudSDF(p, iTime * speed, motion, seed, blend);
#else
    return cloudSDF(p, 0.0, 0.0, 0, blend);
#endif
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec3 ro = cameraRayOrigin();
    vec3 rd = cameraRayDir(fragCoord);
    vec3 sunDir = normalize(vec3(-0.5, 0.8, -0.35));
    vec3 color = skyColor(rd, sunDir);
    float t = sphereTrace(ro, rd, 30.0, 128, 1e-3);
    if (t > 0.0) {
        vec3 p = ro + rd * t;
        vec3 n = tetrahedronNormal(p, 2e-3);
        float shadow = softShadow(p + n * 4e-3, sunDir, 0.02, 8.0, 6.0);
        // Wrapped diffuse keeps the shaded side soft and bright, as cartoon clouds are.
        float light = saturate(0.5 + 0.5 * dot(n, sunDir)) * mix(0.35, 1.0, shadow);
        vec3 shade = vec3(0.50, 0.58, 0.76);
        vec3 lit = vec3(1.0, 0.98, 0.95);
        color = mix(shade, lit, light);
        color = mix(color, rim_color, rimLight(n, rd, rim_width, 0.05));
    }
    fragColor = vec4(pow(saturate(color), vec3(1.0 / 2.2)), 1.0);
}
