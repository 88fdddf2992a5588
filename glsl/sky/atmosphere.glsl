// A physically based atmosphere after Hillaire 2020 ("A Scalable and Production Ready Sky and
// Atmosphere Rendering Technique", EGSR), with Bruneton & Neyret's transmittance look-up mapping.
// No main. Units: km; sigma in 1/km. Earth-like constants (Hillaire's Table 1 / Bruneton's demo):
// Rayleigh scattering (5.802, 13.558, 33.1)e-3 /km, scale height 8 km; Mie scattering 3.996e-3,
// extinction 4.44e-3 /km, scale height 1.2 km, HG g = 0.8; ozone absorption (0.650, 1.881, 0.085)e-3
// /km in a tent 30 km wide about 25 km. Positions are relative to the planet's centre.
#include "../lib/common.glsl"

const float ATMO_PI = 3.14159265358979;
const float BOTTOM_RADIUS = 6360.0;
const float TOP_RADIUS = 6460.0;
const vec3 RAYLEIGH_SCATTERING = vec3(5.802, 13.558, 33.1) * 1e-3;
const float RAYLEIGH_SCALE_HEIGHT = 8.0;
const float MIE_SCATTERING = 3.996e-3;
const float MIE_EXTINCTION = 4.44e-3;
const float MIE_SCALE_HEIGHT = 1.2;
const float MIE_G = 0.8;
const vec3 OZONE_ABSORPTION = vec3(0.650, 1.881, 0.085) * 1e-3;

// Scattering and extinction coefficients at height h (km above the ground).
struct Medium { vec3 rayleigh; float mie; vec3 extinction; };

Medium mediumAt(float h) {
    h = max(h, 0.0);
    float rayleigh_density = exp(-h / RAYLEIGH_SCALE_HEIGHT);
    float mie_density = exp(-h / MIE_SCALE_HEIGHT);
    float ozone_density = max(0.0, 1.0 - abs(h - 25.0) / 15.0);
    Medium m;
    m.rayleigh = RAYLEIGH_SCATTERING * rayleigh_density;
    m.mie = MIE_SCATTERING * mie_density;
    m.extinction = m.rayleigh + vec3(MIE_EXTINCTION * mie_density) + OZONE_ABSORPTION * ozone_density;
    return m;
}

// Rayleigh phase 3/(16 pi) (1 + cos^2) and Cornette-Shanks Mie phase; per steradian.
float rayleighPhase(float cos_theta) { return 3.0 / (16.0 * ATMO_PI) * (1.0 + cos_theta * cos_theta); }
float miePhase(float cos_theta) {
    float g2 = MIE_G * MIE_G;
    float k = 3.0 / (8.0 * ATMO_PI) * (1.0 - g2) / (2.0 + g2);
    return k * (1.0 + cos_theta * cos_theta) / pow(1.0 + g2 - 2.0 * MIE_G * cos_theta, 1.5);
}

// Distance from radius r along cos-zenith mu to the sphere of radius R (the far intersection), or -1.
float distanceToSphere(float r, float mu, float R) {
    float disc = r * r * (mu * mu - 1.0) + R * R;
    if (disc < 0.0) return -1.0;
    float s = sqrt(disc);
    float far_t = -r * mu + s, near_t = -r * mu - s;
    if (near_t > 0.0) return near_t;  // from outside: the first hit
    return far_t;
}

// Whether the ray from radius r along mu hits the ground.
bool hitsGround(float r, float mu) {
    return mu < 0.0 && r * r * (mu * mu - 1.0) + BOTTOM_RADIUS * BOTTOM_RADIUS >= 0.0;
}

// Bruneton's mapping of (r, mu) for rays that do not hit the ground onto [0, 1]^2 (x: mu, y: r).
vec2 transmittanceUv(float r, float mu) {
    float H = sqrt(TOP_RADIUS * TOP_RADIUS - BOTTOM_RADIUS * BOTTOM_RADIUS);
    float rho = sqrt(max(r * r - BOTTOM_RADIUS * BOTTOM_RADIUS, 0.0));
    float d = max(-r * mu + sqrt(max(r * r * (mu * mu - 1.0) + TOP_RADIUS * TOP_RADIUS, 0.0)), 0.0);
    float d_min = TOP_RADIUS - r, d_max = rho + H;
    return vec2((d - d_min) / max(d_max - d_min, 1e-6), rho / H);
}

// The inverse: (r, mu) of a texel centre uv.
vec2 transmittanceRMu(vec2 uv) {
    float H = sqrt(TOP_RADIUS * TOP_RADIUS - BOTTOM_RADIUS * BOTTOM_RADIUS);
    float rho = H * uv.y;
    float r = sqrt(rho * rho + BOTTOM_RADIUS * BOTTOM_RADIUS);
    float d_min = TOP_RADIUS - r, d_max = rho + H;
    float d = d_min + uv.x * (d_max - d_min);
    float mu = d == 0.0 ? 1.0 : clamp((H * H - rho * rho - d * d) / (2.0 * r * d), -1.0, 1.0);
    return vec2(r, mu);
}

// Optical depth (per colour) from radius r along mu to the top of the atmosphere, `steps` midpoints.
vec3 opticalDepthToTop(float r, float mu, int steps) {
    float length_km = distanceToSphere(r, mu, TOP_RADIUS);
    float dt = length_km / float(steps);
    vec3 depth = vec3(0.0);
    for (int i = 0; i < steps; ++i) {
        float t = (float(i) + 0.5) * dt;
        float ri = sqrt(r * r + t * t + 2.0 * r * mu * t);
        depth += mediumAt(ri - BOTTOM_RADIUS).extinction * dt;
    }
    return depth;
}
