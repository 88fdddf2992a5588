// Fig. 7: torus, spheres, cube and round cube on a ground plane, sphere traced, lit by a
// sun with soft shadows and a sky ambient term.
#include "lib/common.glsl"
#include "lib/camera.glsl"
#include "lib/sdf.glsl"
#include "lib/raymarch.glsl"

const int MATERIAL_GROUND = 0;
const int MATERIAL_TORUS = 1;
const int MATERIAL_SPHERE = 2;
const int MATERIAL_BOX = 3;
const int MATERIAL_ROUND_BOX = 4;

// x: distance, y: material id of the closest primitive.
vec2 closestPrimitive(vec3 p) {
    vec2 best = vec2(sdPlane(p, vec3(0.0, 1.0, 0.0), 0.0), MATERIAL_GROUND);
    float d;
    d = sdTorus(p - vec3(-2.1, 0.35, 0.3), vec2(0.7, 0.35));
    if (d < best.x) best = vec2(d, MATERIAL_TORUS);
    d = opUnion(sdSphere(p - vec3(-0.55, 0.6, -0.9), 0.6), sdSphere(p - vec3(0.15, 0.35, -1.8), 0.35));
    if (d < best.x) best = vec2(d, MATERIAL_SPHERE);
    d = sdBox(p - vec3(0.75, 0.55, 0.8), vec3(0.55));
    if (d < best.x) best = vec2(d, MATERIAL_BOX);
    d = sdRoundBox(p - vec3(2.3, 0.55, -0.1), vec3(0.55), roundness);
    if (d < best.x) best = vec2(d, MATERIAL_ROUND_BOX);
    return best;
}

float sceneSDF(vec3 p) { return closestPrimitive(p).x; }

vec3 albedo(int material, vec3 p) {
    if (material == MATERIAL_GROUND) {
        float checker = mod(floor(p.x) + floor(p.z), 2.0);
        return mix(vec3(0.55), vec3(0.72), checker);
    }
    if (material == MATERIAL_TORUS) return vec3(0.85, 0.35, 0.25);
    if (material == MATERIAL_SPHERE) return vec3(0.30, 0.55, 0.85);
    if (material == MATERIAL_BOX) return vec3(0.35, 0.75, 0.40);
    return vec3(0.90, 0.75, 0.30);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec3 ro = cameraRayOrigin();
    vec3 rd = cameraRayDir(fragCoord);
    vec3 sunDir = normalize(sun_direction);
    vec3 color = skyColor(rd, sunDir);
    float t = sphereTrace(ro, rd, 60.0, 160, 1e-3);
    if (t > 0.0) {
        vec3 p = ro + rd * t;
        vec3 n = tetrahedronNormal(p, 1e-3);
        int material = int(closestPrimitive(p).y);
        float shadow = softShadow(p + n * 2e-3, sunDir, 0.01, 20.0, shadow_hardness);
        vec3 sunLight = vec3(1.0, 0.95, 0.85) * diffuse(n, sunDir) * shadow;
        vec3 skyLight = vec3(0.35, 0.45, 0.6) * (0.5 + 0.5 * n.y);
        vec3 lit = albedo(material, p) * (sunLight + skyLight);
        // Distance haze blends the ground plane into the sky toward the horizon.
        color = mix(lit, skyColor(rd, sunDir), 1.0 - exp(-0.002 * t * t));
    }
    fragColor = vec4(pow(saturate(color), vec3(1.0 / 2.2)), 1.0);
}
