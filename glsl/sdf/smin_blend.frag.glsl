// Fig. 8: the same pair of spheres joined with the polynomial smooth minimum (eq. 3-4 as
// intended), blend strength 0 in the left half and `strength` in the right half.
#include "lib/common.glsl"
#include "lib/sdf.glsl"
#include "lib/raymarch.glsl"

// Set per half before tracing; sceneSDF has no other way to receive it.
float blendStrength = 0.0;

float sceneSDF(vec3 p) {
    float left = sdSphere(p - vec3(-0.42, 0.0, 0.0), 0.5);
    float right = sdSphere(p - vec3(0.42, 0.05, 0.1), 0.45);
    return sminPolynomial(left, right, blendStrength);
}

// Ray through a pixel of one half: each half shows the central half of the camera's
// horizontal field of view, so both keep the camera's aspect and pixel size.
vec3 halfViewRayDir(vec2 localCoord, vec2 halfSize) {
    vec2 ndc = vec2((localCoord.x / halfSize.x * 2.0 - 1.0) * 0.5, localCoord.y / halfSize.y * 2.0 - 1.0);
    vec4 nearPoint = uInvViewProjection * vec4(ndc, -1.0, 1.0);
    vec4 farPoint = uInvViewProjection * vec4(ndc, 1.0, 1.0);
    return normalize(farPoint.xyz / farPoint.w - nearPoint.xyz / nearPoint.w);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 halfSize = vec2(iResolution.x * 0.5, iResolution.y);
    bool rightHalf = fragCoord.x >= halfSize.x;
    blendStrength = rightHalf ? strength : 0.0;
    vec2 localCoord = vec2(fragCoord.x - (rightHalf ? halfSize.x : 0.0), fragCoord.y);
    vec3 ro = uCameraPos;
    vec3 rd = halfViewRayDir(localCoord, halfSize);
    vec3 sunDir = normalize(vec3(0.4, 0.7, -0.6));
    vec3 color = skyColor(rd, sunDir);
    float t = sphereTrace(ro, rd, 20.0, 128, 1e-4);
    if (t > 0.0) {
        vec3 p = ro + rd * t;
        vec3 n = tetrahedronNormal(p, 1e-3);
        float shadow = softShadow(p + n * 2e-3, sunDir, 0.01, 5.0, 16.0);
        vec3 base = vec3(0.92, 0.93, 0.96);
        color = base * (vec3(1.0, 0.96, 0.9) * diffuse(n, sunDir) * shadow + vec3(0.3, 0.38, 0.5) * (0.6 + 0.4 * n.y));
    }
    // A thin divider marks the two halves.
    if (abs(fragCoord.x - halfSize.x) < 1.0) color = vec3(0.15);
    fragColor = vec4(pow(saturate(color), vec3(1.0 / 2.2)), 1.0);
}
