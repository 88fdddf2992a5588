// Radiance through the atmosphere (atmosphere.glsl, lookup.glsl): the in-scattered light along a
// view segment (single scattering of the sun with Rayleigh and Mie phases plus Hillaire's multiple
// scattering sigma_s * Psi_ms, integrated per step as (S - S exp(-sigma_t dt)) / sigma_t) and its
// transmittance (the sun's single scattering in the air shadowed by SKY_SUN_SHADOW(p, sun) when the
// including file defines it: light shafts); the sun's disc with limb darkening; the ground (shadowed by SKY_GROUND_SHADOW(p, sun)
// when the including file defines it, p relative to the planet's centre; plus SKY_GROUND_AMBIENT, the
// sky's mean radiance, if defined). No main. The including file may
// define SKY_SUN_ILLUMINANCE, SKY_SUN_RADIUS (degrees) and SKY_GROUND_ALBEDO (vec3); by default
// they are the parameters sun_illuminance, sun_radius and ground_albedo.
#ifndef SKY_SUN_ILLUMINANCE
#define SKY_SUN_ILLUMINANCE sun_illuminance
#endif
#ifndef SKY_SUN_RADIUS
#define SKY_SUN_RADIUS sun_radius
#endif
#ifndef SKY_GROUND_ALBEDO
#define SKY_GROUND_ALBEDO ground_albedo
#endif

// Radiance of the sun's disc toward rd (0 off the disc): SKY_SUN_ILLUMINANCE spread over the disc,
// with linear limb darkening I(m)/I(1) = 1 - u (1 - m), m the cosine of the angle out of the solar
// surface (u = 0.6 in visible light), normalised (mean 1 - u/3) so the disc delivers the illuminance.
vec3 sunDisc(vec3 rd, vec3 sun) {
    float radius = radians(SKY_SUN_RADIUS);
    float angle = acos(clamp(dot(rd, sun), -1.0, 1.0));
    if (angle >= radius) return vec3(0.0);
    float x = sin(angle) / sin(radius);
    float m = sqrt(max(0.0, 1.0 - x * x));
    const float u = 0.6;
    float solid_angle = 2.0 * ATMO_PI * (1.0 - cos(radius));
    return vec3(SKY_SUN_ILLUMINANCE / solid_angle * (1.0 - u * (1.0 - m)) / (1.0 - u / 3.0));
}

// In-scattered radiance along ro + rd t, 0 < t < min(max_t, the atmosphere's or the ground's
// boundary), in `steps` steps; transmittance: of that segment. ro relative to the planet's centre.
vec3 atmosphereSegment(vec3 ro, vec3 rd, vec3 sun, float max_t, int steps, out vec3 transmittance) {
    float r = length(ro), mu = dot(ro, rd) / r;
    float boundary = hitsGround(r, mu) ? distanceToSphere(r, mu, BOTTOM_RADIUS) : distanceToSphere(r, mu, TOP_RADIUS);
    float length_km = min(max(boundary, 0.0), max_t);
    float cos_theta = dot(rd, sun);
    float phase_r = rayleighPhase(cos_theta), phase_m = miePhase(cos_theta);
    vec3 radiance = vec3(0.0), throughput = vec3(1.0);
    float dt = length_km / float(steps);
    for (int i = 0; i < steps; ++i) {
        vec3 p = ro + rd * ((float(i) + 0.5) * dt);
#ifdef SKY_SUN_SHADOW
        if (SKY_SHAFTS_ON) {
            // light shafts: the samples crowd toward the camera (t = u^2 length), where the clouds'
            // shadows are, at a jittered u in each step (SKY_SHAFT_JITTER in [0, 1): noise, not bands)
            float u = (float(i) + SKY_SHAFT_JITTER) / float(steps);
            dt = 2.0 * u * length_km / float(steps);
            p = ro + rd * (u * u * length_km);
        }
#endif
        float rp = length(p);
        float mu_sun = dot(p, sun) / rp;
        Medium m = mediumAt(rp - BOTTOM_RADIUS);
        vec3 single = (m.rayleigh * phase_r + vec3(m.mie * phase_m)) * transmittanceToSpace(rp, mu_sun);
#ifdef SKY_SUN_SHADOW
        single *= SKY_SUN_SHADOW(p, sun);  // the including file's shadow of the air (light shafts)
#endif
        vec3 multiple = (m.rayleigh + vec3(m.mie)) * multipleScattering(rp, mu_sun);
        vec3 source = SKY_SUN_ILLUMINANCE * (single + multiple);
        vec3 step_t = exp(-m.extinction * dt);
        radiance += throughput * source * (1.0 - step_t) / max(m.extinction, vec3(1e-9));
        throughput *= step_t;
    }
    transmittance = throughput;
    return radiance;
}

// Radiance toward rd from ro: the whole ray through the atmosphere, then the ground (lit by the
// transmitted sun) or, with_disc, the sun's disc (without it: the light a path tracer's escaping paths
// see, which reach the sun by next-event estimation).
vec3 atmosphereRadiance(vec3 ro, vec3 rd, vec3 sun, int steps, bool with_disc) {
    vec3 transmittance;
    vec3 radiance = atmosphereSegment(ro, rd, sun, 1e9, steps, transmittance);
    float r = length(ro), mu = dot(ro, rd) / r;
    if (hitsGround(r, mu)) {
        vec3 p = ro + rd * distanceToSphere(r, mu, BOTTOM_RADIUS);
        float mu_sun = max(dot(normalize(p), sun), 0.0);
        float shadow = 1.0;
#ifdef SKY_GROUND_SHADOW
        shadow = SKY_GROUND_SHADOW(p, sun);  // the including file's shadow of whatever is above
#endif
        radiance += transmittance * SKY_GROUND_ALBEDO / ATMO_PI * SKY_SUN_ILLUMINANCE * mu_sun * shadow
                  * transmittanceToSpace(BOTTOM_RADIUS, mu_sun);
#ifdef SKY_GROUND_AMBIENT
        // Skylight: a Lambertian ground under sky of mean radiance L reflects albedo * L.
        radiance += transmittance * SKY_GROUND_ALBEDO * SKY_GROUND_AMBIENT;
#endif
    } else if (with_disc) {
        radiance += transmittance * sunDisc(rd, sun);
    }
    return radiance;
}

vec3 atmosphereRadiance(vec3 ro, vec3 rd, vec3 sun, int steps) { return atmosphereRadiance(ro, rd, sun, steps, true); }
