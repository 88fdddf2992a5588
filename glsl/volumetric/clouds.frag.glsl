// Ray-marched cloud layer under a sky (paper sec. 3.2-3.3, Figs. 16-18). Units: km, sigma in 1/km.
// Density: weather map coverage (eq. 18), shape rounding (eq. 19), a height profile, Perlin-Worley
// shape noise eroded by detail noise, all moving with the wind. Lighting: a light march toward the
// sun with Beer's law, dual-lobe HG phase (eq. 11), ambient sky light, optional powder term.
// Writes linear radiance: rgb = clouds composited over the sky, a = view transmittance through clouds.
#include "lib/common.glsl"
#include "lib/camera.glsl"
#include "lib/phase.glsl"
#include "lib/volume.glsl"

// Fraction of the cloud layer's height at altitude y: 0 at cloud_bottom, 1 at cloud_top.
float heightFraction(float y) { return saturate((y - cloud_bottom) / (cloud_top - cloud_bottom)); }

// Horizontal wind displacement at time iTime, km.
vec3 windOffset() { return vec3(wind.x, 0.0, wind.y) * iTime; }

// Cloud density (dimensionless, about [0, 1]) at p in km; with_detail = false skips the detail
// erosion (cheaper, used by the light march).
float cloudDensity(vec3 p, bool with_detail) {
    float h = heightFraction(p.y);
    vec3 moved = p + windOffset();
    vec4 w = texture(weather, moved.xz / weather_size);
    float coverage_here = weatherCoverage(w.r, w.g, coverage);
    float altering = shapeAltering(h, w.b);
    if (coverage_here * altering <= 0.0) return 0.0;
    // Tops lean downwind, as wind shear pushes them.
    vec3 shape_pos = moved + vec3(wind.x, 0.0, wind.y) * (h * 0.5 / max(length(wind), 1e-3));
    vec4 s = texture(shape, shape_pos / shape_size);
    float low_freq_fbm = 0.625 * s.g + 0.25 * s.b + 0.125 * s.a;
    float base_shape = remap(s.r, -(1.0 - low_freq_fbm), 1.0, 0.0, 1.0);
    float shaped = saturate(remap(base_shape * altering, 1.0 - coverage * coverage_here, 1.0, 0.0, 1.0));
    if (shaped <= 0.0) return 0.0;
    float profile = densityProfile(h, w.a, density);
    if (!with_detail) return shaped * profile;
    // Detail noise moves faster than the shape; wispy at the bottom, billowy at the top.
    vec4 d = texture(detail, (moved + windOffset() * 1.5) / detail_size);
    // Stretched: the fbm's spread (not its mean) is what carves detail into the edges.
    float detail_fbm = saturate(remap(0.625 * d.r + 0.25 * d.g + 0.125 * d.b, 0.3, 0.7, 0.0, 1.0));
    float erosion = detail_strength * exp(-coverage * 0.75) * mix(detail_fbm, 1.0 - detail_fbm, saturate(h * 5.0));
    // Remapping by the erosion removes more where `shaped` is small: the edges erode most.
    return saturate(remap(shaped, erosion, 1.0, 0.0, 1.0)) * profile;
}

// Sky radiance toward unit direction rd: zenith/horizon gradient, sun glow and disc, hazy ground.
vec3 skyRadiance(vec3 rd, vec3 sun) {
    float up = max(rd.y, 0.0);
    vec3 sky = mix(sky_horizon, sky_zenith, pow(up, 0.45));
    float cos_sun = dot(rd, sun);
    sky += sun_color * sun_intensity * (0.002 * phaseHG(cos_sun, 0.8) + step(0.99996, cos_sun) * 2.0);
    vec3 ground = mix(sky_horizon * 0.7, vec3(0.09, 0.1, 0.08), saturate(-rd.y * 5.0));
    return rd.y >= 0.0 ? sky : ground;
}

// Sun transmittance from p: light_steps samples toward the sun up to the layer top (eq. 15).
// Returns the optical depth, so the caller can apply Beer's law and the powder term.
float lightOpticalDepth(vec3 p, vec3 sun) {
    float to_top = (cloud_top - p.y) / max(sun.y, 0.05);
    float dt = min(to_top, light_distance) / float(light_steps);
    float depth = 0.0;
    for (int i = 0; i < light_steps; ++i) {
        depth += cloudDensity(p + sun * ((float(i) + 0.5) * dt), false) * dt;
    }
    return depth * extinction * light_absorption;
}

void main() {
    vec3 ro = cameraRayOrigin();
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec3 sun = normalize(sun_dir);
    vec3 background = skyRadiance(rd, sun);

    // The layer is the slab cloud_bottom < y < cloud_top, cut at max_distance.
    float t_bottom = (cloud_bottom - ro.y) / rd.y, t_top = (cloud_top - ro.y) / rd.y;
    float t_enter = max(min(t_bottom, t_top), 0.0);
    float t_exit = min(max(t_bottom, t_top), max_distance);
    if (abs(rd.y) < 1e-5) { t_enter = 0.0; t_exit = (ro.y > cloud_bottom && ro.y < cloud_top) ? max_distance : 0.0; }

    vec3 radiance = vec3(0.0);
    float transmittance = 1.0;
    float weighted_distance = 0.0;
    if (t_exit > t_enter) {
        float cos_theta = dot(rd, sun);
        float phase = phaseDualHG(cos_theta, g_forward, g_back, back_scatter);
        vec3 sun_radiance = sun_color * sun_intensity;
        float dt = (t_exit - t_enter) / float(view_steps);
        // Per-pixel jitter of the sample positions trades banding for fine noise.
        float jitter = hash_to_unit(uint(gl_FragCoord.x) * 1973u + uint(gl_FragCoord.y) * 9277u);
        for (int i = 0; i < view_steps; ++i) {
            float t = t_enter + (float(i) + jitter) * dt;
            vec3 p = ro + rd * t;
            if (cloudDensity(p, false) <= 0.0) continue;
            float cloud = cloudDensity(p, true);
            if (cloud <= 0.0) continue;
            float sigma = cloud * extinction;
            float light_depth = lightOpticalDepth(p, sun);
            float sun_transmittance = saturate((beer(light_depth) - darkness_threshold) / (1.0 - darkness_threshold));
            if (use_powder) {
                // Powder darkens thin, sun-facing edges; it fades out when looking toward the sun.
                sun_transmittance *= mix(1.0, powder(2.0 * light_depth + sigma * 0.05), 0.5 - 0.5 * cos_theta);
            }
            float h = heightFraction(p.y);
            vec3 ambient = ambient_strength * mix(sky_horizon * 0.25, sky_zenith, h);
            // Uniform sky light scattered by any normalised phase function gives back the sky radiance.
            vec3 source = sun_radiance * phase * sun_transmittance + ambient;
            float before = transmittance;
            integrateStep(integrator, radiance, transmittance, source, sigma, albedo, dt);
            weighted_distance += (before - transmittance) * t;
            if (transmittance < 0.01) break;
        }
    }
    // Aerial perspective: distant clouds fade into the horizon haze.
    float opacity = 1.0 - transmittance;
    float cloud_distance = opacity > 0.0 ? weighted_distance / opacity : 0.0;
    float haze = 1.0 - exp(-cloud_distance / haze_distance);
    radiance = mix(radiance, opacity * sky_horizon, haze);
    fragColor = vec4(radiance + transmittance * background, transmittance);
}
