// Participating-media helpers: ray/box intersection, the paper's cloud density terms (sec. 3.2.2)
// and per-step integration of the volume rendering equation (sec. 3.1.6). No #version, no main.
// Needs lib/common.glsl (saturate, remap). Units: distances in scene units, sigma in 1/unit.

// Ray (origin ro, unit direction rd) against the box [box_min, box_max]; entry/exit distances
// (entry clamped to 0 when ro is inside); false when the ray misses or the box is behind it.
bool intersectBox(vec3 ro, vec3 rd, vec3 box_min, vec3 box_max, out float t_enter, out float t_exit) {
    vec3 inv = 1.0 / rd;
    vec3 t0 = (box_min - ro) * inv;
    vec3 t1 = (box_max - ro) * inv;
    vec3 tmin = min(t0, t1), tmax = max(t0, t1);
    t_enter = max(max(tmin.x, tmin.y), max(tmin.z, 0.0));
    t_exit = min(min(tmax.x, tmax.y), tmax.z);
    return t_exit > t_enter;
}

// Distance from a point inside the box to its boundary along unit direction rd.
float distanceToBoxExit(vec3 p, vec3 rd, vec3 box_min, vec3 box_max) {
    vec3 inv = 1.0 / rd;
    vec3 t = max((box_min - p) * inv, (box_max - p) * inv);
    return max(min(min(t.x, t.y), t.z), 0.0);
}

// Weather-map coverage WM_c (eq. 18) from channels w_c0 (R), w_c1 (G) and global coverage g_c in [0, 1].
float weatherCoverage(float w_c0, float w_c1, float global_coverage) {
    return max(w_c0, saturate(global_coverage - 0.5) * w_c1 * 2.0);
}

// Shape altering SA = SR_b * SR_t (eq. 19): rounds cloud bottoms and tops. height_fraction p_h in [0, 1]
// of the cloud layer, peak_height w_h in (0, 1] from the weather map's B channel.
float shapeAltering(float height_fraction, float peak_height) {
    float round_bottom = saturate(remap(height_fraction, 0.0, 0.07, 0.0, 1.0));
    float round_top = saturate(remap(height_fraction, peak_height * 0.2, peak_height, 1.0, 0.0));
    return round_bottom * round_top;
}

// Cloud-type height gradient (after Schneider 2015, "The real-time volumetric cloudscapes of Horizon
// Zero Dawn", and GPU Pro 7): how much cloud a type allows at height_fraction p_h in [0, 1] of the
// layer (0 outside it). Each of the three types is a ramp up then down over p_h,
// SAT(R(p_h, a, b, 0, 1)) * SAT(R(p_h, c, d, 1, 0)) with (a, b, c, d) from the CLOUD_TYPE_* below;
// cloud_type in [0, 1] blends them: 0 stratus (low and thin), 0.5 cumulus (a flat base, rounded
// tops halfway up), 1 cumulonimbus (the whole layer), linearly in between.
const vec4 CLOUD_TYPE_STRATUS = vec4(0.0, 0.05, 0.15, 0.3);
const vec4 CLOUD_TYPE_CUMULUS = vec4(0.0, 0.06, 0.4, 0.7);
const vec4 CLOUD_TYPE_CUMULONIMBUS = vec4(0.0, 0.05, 0.75, 1.0);

float cloudTypeRamp(float height_fraction, vec4 ramp) {
    return saturate(remap(height_fraction, ramp.x, ramp.y, 0.0, 1.0)) *
           saturate(remap(height_fraction, ramp.z, ramp.w, 1.0, 0.0));
}

float cloudTypeGradient(float height_fraction, float cloud_type) {
    float t = saturate(cloud_type);
    float stratus = 1.0 - saturate(2.0 * t);
    float cumulus = 1.0 - abs(2.0 * t - 1.0);
    float cumulonimbus = saturate(2.0 * t - 1.0);
    return stratus * cloudTypeRamp(height_fraction, CLOUD_TYPE_STRATUS) +
           cumulus * cloudTypeRamp(height_fraction, CLOUD_TYPE_CUMULUS) +
           cumulonimbus * cloudTypeRamp(height_fraction, CLOUD_TYPE_CUMULONIMBUS);
}

// Density profile over height (after Haggstrom 2018): a quick rise above the base, denser toward the
// top, fading at the very top. height_fraction in [0, 1]; weather_density from the weather map's A.
float densityProfile(float height_fraction, float weather_density, float global_density) {
    float bottom = mix(0.3, 1.0, height_fraction) * saturate(remap(height_fraction, 0.0, 0.1, 0.0, 1.0));
    float top = saturate(remap(height_fraction, 0.9, 1.0, 1.0, 0.0));
    return global_density * bottom * top * weather_density * 2.0;
}

// Beer-Lambert transmittance for optical depth tau = integral of sigma_t ds (dimensionless).
float beer(float optical_depth) { return exp(-optical_depth); }

// Schneider's powder term: darkens sample points the light has barely entered (edges facing the viewer).
float powder(float optical_depth) { return 1.0 - exp(-2.0 * optical_depth); }

// One step of length dt through a medium with extinction sigma_t (constant over the step) and
// single-scattering albedo; source radiance J (the phase-weighted in-scattered light per unit
// scattering, e.g. L_sun * p(theta) * T_sun + ambient) constant over the step.
// Exact integral of T(t) * sigma_s * J over the step: T * J * albedo * (1 - exp(-sigma_t dt)),
// i.e. (S - S exp(-sigma_t dt)) / sigma_t with S = sigma_s J; correct at any step count.
void integrateStepAnalytic(inout vec3 radiance, inout float transmittance, vec3 source,
                           float sigma_t, float albedo, float dt) {
    float step_transmittance = exp(-sigma_t * dt);
    radiance += transmittance * source * albedo * (1.0 - step_transmittance);
    transmittance *= step_transmittance;
}

// The paper's accumulation (eqs. 15-17): a Riemann sum L += T * sigma_s * J * dt with T taken at the
// start of the step, then T *= exp(-sigma_t dt); over-brightens when sigma_t dt is not small.
void integrateStepPaper(inout vec3 radiance, inout float transmittance, vec3 source,
                        float sigma_t, float albedo, float dt) {
    radiance += transmittance * source * albedo * sigma_t * dt;
    transmittance *= exp(-sigma_t * dt);
}

// Integrator selection by the scenes' `integrator` parameter: 0 analytic (default), 1 paper (eqs. 15-17).
void integrateStep(int integrator, inout vec3 radiance, inout float transmittance, vec3 source,
                   float sigma_t, float albedo, float dt) {
    if (integrator == 1) integrateStepPaper(radiance, transmittance, source, sigma_t, albedo, dt);
    else integrateStepAnalytic(radiance, transmittance, source, sigma_t, albedo, dt);
}
