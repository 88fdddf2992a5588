// Cartoon cloud shape shared by cartoon_cloud and phantom_cloud: spheres stacked into a cloud and
// joined with the polynomial smooth min (paper sec. 2.3). Units: world units; no main.
#include "lib/common.glsl"
#include "lib/sdf.glsl"

const int CLOUD_SPHERE_COUNT = 13;

// xyz: centre, w: radius. A flat base row, a taller middle and two small side puffs.
const vec4 CLOUD_LAYOUT[CLOUD_SPHERE_COUNT] = vec4[](
    vec4(-2.05, -0.30, 0.05, 0.50), vec4(-1.35, -0.10, 0.00, 0.68), vec4(-0.45, 0.35, 0.05, 0.85),
    vec4(0.55, 0.55, 0.00, 0.95), vec4(1.45, 0.10, 0.05, 0.70), vec4(2.10, -0.25, 0.10, 0.48),
    vec4(-0.95, 0.75, 0.20, 0.50), vec4(0.05, 1.20, 0.15, 0.55), vec4(1.00, 1.05, 0.25, 0.50),
    vec4(-0.50, -0.35, -0.45, 0.55), vec4(0.60, -0.30, -0.50, 0.60), vec4(1.50, -0.35, -0.35, 0.45),
    vec4(-1.50, -0.35, -0.30, 0.45));

// Smooth wandering offset of sphere `index` in [-1, 1]^3, deterministic in (seed, time):
// per axis a sum of two sines whose frequencies (rad/s) and phases are hashed from the seed.
vec3 sphereWander(int index, float time, int seed) {
    vec3 offset = vec3(0.0);
    for (int axis = 0; axis < 3; axis++) {
        uint key = uint(seed) * 7919u + uint(index) * 97u + uint(axis) * 13u;
        float slow = 0.6 + 0.6 * hash_to_unit(key);
        float fast = 1.3 + 1.2 * hash_to_unit(key + 1u);
        float phaseSlow = 6.2831853 * hash_to_unit(key + 2u);
        float phaseFast = 6.2831853 * hash_to_unit(key + 3u);
        // Amplitudes 0.65 + 0.35 sum to 1, which bounds the offset to the unit cube.
        offset[axis] = 0.65 * sin(slow * time + phaseSlow) + 0.35 * sin(fast * time + phaseFast);
    }
    return offset;
}

// Signed distance to the cloud; wanderRadius: how far (world units, per axis) each sphere may
// move from its place; blend: smooth-min strength k (eq. 4).
float cloudSDF(vec3 p, float time, float wanderRadius, int seed, float blend) {
    float dist = 1e10;
    for (int i = 0; i < CLOUD_SPHERE_COUNT; i++) {
        vec3 centre = CLOUD_LAYOUT[i].xyz;
        if (wanderRadius > 0.0) centre += wanderRadius * sphereWander(i, time, seed);
        dist = sminPolynomial(dist, sdSphere(p - centre, CLOUD_LAYOUT[i].w), blend);
    }
    return dist;
}
