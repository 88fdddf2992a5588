// Test-only: one row per quantity, one pixel per sample.
//   row 0: (a, b, sminPolynomial(a, b, k), sminPolynomial(a, b, 0))  a swept around b
//   row 1: (a, b, sminCubic(a, b, k), sminExponential(a, b, k))      same sweep
//   row 2: (a = b, sminPolynomial, sminCubic, sminExponential)        a = b exactly
//   rows 3-7: (p, sdSphere / sdBox / sdRoundBox / sdTorus / sdPlane) at scattered points p
//   row 8: (sphere, box, opUnion, opIntersection) at the points of row 3; row 9: (sphere, box, opSubtraction, 0)
#include "lib/sdf.glsl"

void main() {
    int x = int(gl_FragCoord.x);
    int row = int(gl_FragCoord.y);
    float u = (float(x) + 0.5) / iResolution.x;
    float b = b_value;
    float a = b + span * (2.0 * u - 1.0);
    float s = float(x);
    vec3 p = 1.6 * vec3(sin(1.3 * s), cos(0.7 * s + 0.4), sin(2.1 * s + 1.0));
    vec4 value = vec4(0.0);
    if (row == 0) value = vec4(a, b, sminPolynomial(a, b, k), sminPolynomial(a, b, 0.0));
    else if (row == 1) value = vec4(a, b, sminCubic(a, b, k), sminExponential(a, b, k));
    else if (row == 2) {
        float c = 4.0 * u - 2.0;
        value = vec4(c, sminPolynomial(c, c, k), sminCubic(c, c, k), sminExponential(c, c, k));
    }
    else if (row == 3) value = vec4(p, sdSphere(p, 0.8));
    else if (row == 4) value = vec4(p, sdBox(p, vec3(0.5, 0.8, 0.3)));
    else if (row == 5) value = vec4(p, sdRoundBox(p, vec3(0.5, 0.8, 0.3), 0.2));
    else if (row == 6) value = vec4(p, sdTorus(p, vec2(0.9, 0.25)));
    else if (row == 7) value = vec4(p, sdPlane(p, normalize(vec3(0.3, 1.0, -0.2)), 0.25));
    else {
        float sphere = sdSphere(p, 0.8);
        float box = sdBox(p, vec3(0.5, 0.8, 0.3));
        value = row == 8 ? vec4(sphere, box, opUnion(sphere, box), opIntersection(sphere, box))
                         : vec4(sphere, box, opSubtraction(sphere, box), 0.0);
    }
    fragColor = value;
}
