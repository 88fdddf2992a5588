// The cloud layer's density, sky and view march, shared by the full-frame scene (clouds.frag.glsl)
// and the temporal scene (sparse.frag.glsl). Units: km, sigma in 1/km. No main.
// Density: weather map coverage (eq. 18), shape rounding (eq. 19) or a cloud-type height gradient
// (Schneider 2015), a height profile, Perlin-Worley shape noise eroded by detail noise, all moving
// with the wind. Lighting: a light march toward the
// sun with Beer's law, dual-lobe HG phase (eq. 11), ambient sky light, optional powder term.
// march_mode 0 is the paper's fixed-step march (view_steps equal steps through the layer, the full
// density and a light_steps light march at every sample, no early exit); march_mode 1 is the fast
// march (see marchFast). A program that runs only one of them defines MARCH_FIXED_ONLY or
// MARCH_FAST_ONLY before including this file: marchCloudLayer then leaves the other out.
#include "lib/common.glsl"
#include "lib/camera.glsl"
#include "lib/phase.glsl"
#include "lib/volume.glsl"
#include "lib/multiple_scattering.glsl"
#include "sun_disc.glsl"

// The octaves of ms_model 1 (lib/multiple_scattering.glsl): ms_octaves, or 1 (none) with the other models.
int marchOctaves() { return ms_model == 1 ? ms_octaves : 1; }

// PHYSICAL_SKY (scene volumetric_clouds_sky): the sky, the sunlight reaching the clouds, their
// ambient light and their aerial perspective all come from the atmosphere of glsl/sky/ (Hillaire
// 2020; the passes read its baked tables `transmittance` and `multiscattering`, and `sky_ambient`).
// The scene's y is height above the ground in km; the planet's centre is BOTTOM_RADIUS below the origin.
#ifdef PHYSICAL_SKY
#define SKY_SUN_ILLUMINANCE sun_intensity
#define SKY_SUN_RADIUS 0.2666
#define SKY_GROUND_ALBEDO vec3(0.08, 0.1, 0.06)
#include "../sky/atmosphere.glsl"
#include "../sky/lookup.glsl"
float groundCloudShadow(vec3 p, vec3 sun);
float airCloudShadow(vec3 p, vec3 sun);
#define SKY_GROUND_SHADOW groundCloudShadow
#define SKY_SUN_SHADOW airCloudShadow
#define SKY_SHAFTS_ON (light_shafts > 0.0)
float interleavedGradientNoise(vec2 pixel, int frame);
#define SKY_SHAFT_JITTER interleavedGradientNoise(floor(gl_FragCoord.xy), iFrame)
#define SKY_GROUND_AMBIENT (texelFetch(sky_ambient, ivec2(0), 0).rgb)
#include "../sky/render.glsl"
vec3 atmospherePoint(vec3 p) { return vec3(p.x, BOTTOM_RADIUS + max(p.y, 0.001), p.z); }  // flat: x, z small next to the radius
#endif

// Height of p above the ground, km: p.y over a flat ground, or with CURVED_EARTH the height above a
// planet of radius planet_radius whose surface touches the origin (the cloud layer is then a
// spherical shell, which meets the horizon as the real one does).
// pointAtAltitude: the scene point over ground position xz at that altitude (its inverse in height).
#ifdef CURVED_EARTH
float altitudeOf(vec3 p) { return length(p + vec3(0.0, planet_radius, 0.0)) - planet_radius; }
vec3 pointAtAltitude(vec2 xz, float altitude) {  // y = sqrt((R + a)^2 - |xz|^2) - R, without R^2's rounding
    float r = planet_radius + altitude;
    return vec3(xz.x, (altitude * (planet_radius + r) - dot(xz, xz)) / (sqrt(r * r - dot(xz, xz)) + planet_radius), xz.y);
}
#else
float altitudeOf(vec3 p) { return p.y; }
vec3 pointAtAltitude(vec2 xz, float altitude) { return vec3(xz.x, altitude, xz.y); }
#endif

// Fraction of the cloud layer's height at altitude y: 0 at cloud_bottom, 1 at cloud_top.
float heightFraction(float y) { return saturate((y - cloud_bottom) / (cloud_top - cloud_bottom)); }

// Time the clouds are at: iTime, unless the including file defines CLOUD_TIME (the path-traced
// reference keeps one time over all its frames).
#ifndef CLOUD_TIME
#define CLOUD_TIME iTime
#endif

// Horizontal wind displacement at time CLOUD_TIME, km.
vec3 windOffset() { return vec3(wind.x, 0.0, wind.y) * CLOUD_TIME; }

// The global density multiplier: the parameter `density`, unless the including file defines it (the
// light grid's bake bakes density 1 and the march scales it: the density is linear in it).
#ifndef CLOUD_DENSITY
#define CLOUD_DENSITY density
#endif

// Cloud type in [0, 1] where the weather map's peak height (B) is w_h: cloud_type, lowered where
// w_h is low by cloud_type_variation (0: the same type everywhere), so shorter and taller clouds mix.
float cloudTypeAt(float w_h) { return saturate(cloud_type * mix(1.0, w_h, cloud_type_variation)); }

// Cloud density (dimensionless, about [0, 1]) at p in km; the height shape is eq. 19's shape
// altering, or with cloud_type >= 0 Schneider's cloud-type gradient (lib/volume.glsl); with_detail = false skips the detail
// erosion (cheaper, used by the light march). The detail only erodes, so the result without detail
// is never below the one with it: a zero without detail is a safe "empty" test.
float cloudDensity(vec3 p, bool with_detail) {
    float h = heightFraction(altitudeOf(p));
    vec3 moved = p + windOffset();
    vec4 w = textureLod(weather, moved.xz / weather_size, 0.0);
    float coverage_here = weatherCoverage(w.r, w.g, coverage);
    float altering = cloud_type < 0.0 ? shapeAltering(h, w.b) : cloudTypeGradient(h, cloudTypeAt(w.b));
    if (coverage_here * altering <= 0.0) return 0.0;
    // Tops lean downwind, as wind shear pushes them.
    vec3 shape_pos = moved + vec3(wind.x, 0.0, wind.y) * (h * 0.5 / max(length(wind), 1e-3));
    vec4 s = textureLod(shape, shape_pos / shape_size, 0.0);
    float low_freq_fbm = 0.625 * s.g + 0.25 * s.b + 0.125 * s.a;
    float base_shape = remap(s.r, -(1.0 - low_freq_fbm), 1.0, 0.0, 1.0);
    float shaped = saturate(remap(base_shape * altering, 1.0 - coverage * coverage_here, 1.0, 0.0, 1.0));
    if (shaped <= 0.0) return 0.0;
    float profile = densityProfile(h, w.a, CLOUD_DENSITY);
    if (!with_detail) return shaped * profile;
    // Detail noise moves faster than the shape; wispy at the bottom, billowy at the top.
    vec4 d = textureLod(detail, (moved + windOffset() * 1.5) / detail_size, 0.0);
    // Stretched: the fbm's spread (not its mean) is what carves detail into the edges.
    float detail_fbm = saturate(remap(0.625 * d.r + 0.25 * d.g + 0.125 * d.b, 0.3, 0.7, 0.0, 1.0));
    float erosion = detail_strength * exp(-coverage * 0.75) * mix(detail_fbm, 1.0 - detail_fbm, saturate(h * 5.0));
    // Remapping by the erosion removes more where `shaped` is small: the edges erode most.
    return saturate(remap(shaped, erosion, 1.0, 0.0, 1.0)) * profile;
}

#ifdef PHYSICAL_SKY
// The sun's transmittance (Beer's law) along q + sun t, t0 < t < t1: 8 steps of the density without
// detail. The cloud shadows of the ground and of the air (light shafts).
float sunThroughLayer(vec3 q, vec3 sun, float t0, float t1) {
    float dt = (t1 - t0) / 8.0;
    float depth = 0.0;
    for (int i = 0; i < 8; ++i) depth += cloudDensity(q + sun * (t0 + (float(i) + 0.5) * dt), false) * dt;
    return beer(depth * extinction * light_absorption);
}

// Cloud shadow on the ground at p (relative to the planet's centre, as the sky's ground point): the
// sun's transmittance through the layer above, 8 steps of the density without detail (Beer's law).
float groundCloudShadow(vec3 p, vec3 sun) {
    if (sun.y < 0.02) return 1.0;
    vec3 q = vec3(p.x, p.y - BOTTOM_RADIUS, p.z);  // the scene's coordinates (flat near the camera)
    return sunThroughLayer(q, sun, cloud_bottom / sun.y, cloud_top / sun.y);
}

// Light shafts (crepuscular rays): the sun's transmittance through the clouds between the air at p
// (relative to the planet's centre) and the sun, across the layer (locally flat, along the local
// vertical), faded in by light_shafts (0: off, no cost).
float airCloudShadow(vec3 p, vec3 sun) {
    if (light_shafts <= 0.0) return 1.0;
    vec3 q = vec3(p.x, p.y - BOTTOM_RADIUS, p.z);  // the scene's coordinates
    float h = altitudeOf(q);
    float mu = dot(normalize(p), sun);
    if (h >= cloud_top || mu < 0.02) return 1.0;
    float transmittance = sunThroughLayer(q, sun, max(cloud_bottom - h, 0.0) / mu, (cloud_top - h) / mu);
    return mix(1.0, transmittance, saturate(light_shafts));
}
#endif

// Sky radiance toward unit direction rd without the sun's disc: zenith/horizon gradient, sun glow,
// hazy ground (what light escaping the clouds sees; the disc is the sun itself); with PHYSICAL_SKY
// the physical sky seen from the camera.
vec3 skyRadianceNoDisc(vec3 rd, vec3 sun) {
#ifdef PHYSICAL_SKY
    return atmosphereRadiance(atmospherePoint(uCameraPos), rd, sun, 24, false);
#endif
    float up = max(rd.y, 0.0);
    vec3 sky = mix(sky_horizon, sky_zenith, pow(up, 0.45));
    sky += sun_color * sun_intensity * 0.002 * phaseHG(dot(rd, sun), 0.8);
    vec3 ground = mix(sky_horizon * 0.7, vec3(0.09, 0.1, 0.08), saturate(-rd.y * 5.0));
    return rd.y >= 0.0 ? sky : ground;
}

// Sky radiance toward unit direction rd: skyRadianceNoDisc plus the sun's disc.
vec3 skyRadiance(vec3 rd, vec3 sun) {
#ifdef PHYSICAL_SKY
    return atmosphereRadiance(atmospherePoint(uCameraPos), rd, sun, 24);
#endif
    float up = max(rd.y, 0.0);
    vec3 sky = mix(sky_horizon, sky_zenith, pow(up, 0.45));
    sky += sun_color * sun_intensity * (0.002 * phaseHG(dot(rd, sun), 0.8) + analyticSunDisc(rd, sun));
    vec3 ground = mix(sky_horizon * 0.7, vec3(0.09, 0.1, 0.08), saturate(-rd.y * 5.0));
    return rd.y >= 0.0 ? sky : ground;
}

// Optical depth toward the sun from p (eq. 15), so the caller can apply Beer's law and the powder
// term. Mode 0: light_steps equal steps up to the layer top or light_distance. Mode 1:
// fast_light_steps steps, each twice as long as the one before, over the same distance: the
// nearest density shades most, the far part only needs to be roughly right.
#ifndef FAST_LIGHT_OPAQUE
#define FAST_LIGHT_OPAQUE 5.3
#endif
// march_mode 1: the optical depth past which the fast light march stops (uniforms only: the fast
// view march computes it once per ray).
float fastLightOpaqueDepth() {
    float opaque_depth = FAST_LIGHT_OPAQUE;
    if (marchOctaves() > 1) opaque_depth /= pow(max(ms_attenuation, 1e-3), float(marchOctaves() - 1));
    // The sunlight kernel (ms_model 2) sees ms_decay of the depth.
    if (ms_model == 2) opaque_depth /= clamp(ms_decay, 1e-3, 1.0);
    return opaque_depth;
}

// Whether the light marches toward the sun read the detail erosion too (the parameter light_detail),
// as the view march and the path tracer do (without it the light sees denser cloud at the edges: the
// default preset's clouds were 13-16 % too dark at noon). A program may define it false: the march
// of before (no detail toward the sun).
#ifndef LIGHT_MARCH_DETAIL
#define LIGHT_MARCH_DETAIL light_detail
#endif

// The fast light march (march_mode 1) as the density (with detail: LIGHT_MARCH_DETAIL) integrated along it, km (times
// extinction * light_absorption it is the optical depth), stopping once that optical depth is past
// opaque_depth (fastLightOpaqueDepth; 1e30: never).
float fastLightPath(vec3 p, vec3 sun, float opaque_depth) {
    float to_top = (cloud_top - altitudeOf(p)) / max(sun.y, 0.05);
    float reach = min(to_top, light_distance);
    float depth = 0.0;
    // Step i has length first * 2^i; the lengths sum to reach.
    float first = reach / (exp2(float(fast_light_steps)) - 1.0);
    float start = 0.0;
    for (int i = 0; i < fast_light_steps; ++i) {
        float dt = first * exp2(float(i));
        depth += cloudDensity(p + sun * (start + 0.5 * dt), LIGHT_MARCH_DETAIL) * dt;
        start += dt;
        // Past this optical depth the sun is below 0.5 %: the rest cannot change the sample.
        // Octave i of the multiple scattering sees ms_attenuation^i of the depth, so with
        // octaves the march goes on until the least attenuated octave is occluded too.
        if (depth * extinction * light_absorption > opaque_depth) break;
    }
    return depth;
}

// The fast light march's optical depth (march_mode 1), stopping past opaque_depth.
float fastLightOpticalDepth(vec3 p, vec3 sun, float opaque_depth) {
    return fastLightPath(p, sun, opaque_depth) * extinction * light_absorption;
}

// SUN_DEPTH (volumetric_clouds' half-resolution march and sun_depth.comp.glsl): the fast light
// march read from the 3D target `sun_depth` instead of marched at every sample. What the light
// march sees, the density, stands still in the clouds' own frame, which the wind carries
// (cloudDensity reads it at p + windOffset()), all but the detail erosion, which drifts half as fast
// again (0.5 wind); so the bake marches it once, at the nodes of a grid fixed in that frame, and the
// view march interpolates it (trilinear filtering); until the next bake the detail's share of the
// light is where the detail was at the bake.
// The grid: a square of side 2 sunDepthHalfSize() about the camera (in the wind's frame at the time of
// the bake), sunDepthLevels(size) heights from cloud_bottom to cloud_top. Texel (i, j, k) of a target
// of size (W, H, L + 1), k < L, is the node x = centre.x + sunDepthUnwarp(2 (i + 0.5) / W - 1) half,
// z likewise with j and H, at the height of level k (cloud_bottom at 0, cloud_top at L - 1); the last layer holds
// the square's centre, texel (0, 0, L) its x and (1, 0, L) its z (wind frame), so the march finds
// the grid wherever the camera and the clock were when it was baked. The bake stores the integral of
// the density at `density` 1 (fastLightPath, no early stop; the density is linear in it), so
// density, extinction and light_absorption change nothing in it.
// The scene bakes it again when a parameter it reads changes and, `every` few seconds of scene
// time or once the camera has moved `camera_moved`, about where the wind has carried the camera to
// (SUN_DEPTH_MARGIN km of drift and camera travel together are allowed for; past them the edge
// nodes stand in for the clouds beyond the square).
#if defined(SUN_DEPTH) || defined(SUN_DEPTH_BAKE)
#ifndef SUN_DEPTH_MARGIN
#define SUN_DEPTH_MARGIN 6.0
#endif
// Half the side of the square, km: the march's reach and the margin.
float sunDepthHalfSize() { return max_distance + SUN_DEPTH_MARGIN; }
// Height levels of a sun_depth target of this size (the last layer is the header).
int sunDepthLevels(ivec3 size) { return size.z - 1; }
// The nodes are closer together near the centre: a node's footprint on screen shrinks with its
// distance, as the detail it must hold does. Offset s from the centre over the half side, in
// [-1, 1] (per axis) to the texture's [-1, 1]: sqrt(|s| + c) - sqrt(c), scaled to reach 1 at 1;
// nodes about 0.2x the evenly spaced ones' spacing at the centre, 0.6x at a tenth of the half
// side, 1.8x at its edge.
#ifndef SUN_DEPTH_WARP
#define SUN_DEPTH_WARP 0.01
#endif
// The warp's scale: 1 / (sqrt(1 + c) - sqrt(c)), so that s = 1 lands on 1.
float sunDepthWarpNorm() { return 1.0 / (sqrt(1.0 + SUN_DEPTH_WARP) - sqrt(SUN_DEPTH_WARP)); }
vec2 sunDepthWarp(vec2 s) {
    return sign(s) * (sqrt(abs(s) + SUN_DEPTH_WARP) - sqrt(SUN_DEPTH_WARP)) * sunDepthWarpNorm();
}
// Its inverse: texture offset w in [-1, 1] to s.
vec2 sunDepthUnwarp(vec2 w) {
    vec2 r = abs(w) / sunDepthWarpNorm() + sqrt(SUN_DEPTH_WARP);
    return sign(w) * (r * r - SUN_DEPTH_WARP);
}

#endif

#ifdef SUN_DEPTH
// Where the grid is at this frame: scene position p (x, z, height) times scale plus offset is its
// offset from the square's centre in half sides (x, z; warped by sunDepthWarp into the texture's
// coordinates) and its texture coordinate in height, capped below the header layer (max_level).
struct SunDepthGrid { vec3 scale; vec3 offset; float max_level; };

SunDepthGrid sunDepthGrid() {
    ivec3 size = textureSize(sun_depth, 0);
    int levels = sunDepthLevels(size);
    vec2 centre = vec2(texelFetch(sun_depth, ivec3(0, 0, levels), 0).r, texelFetch(sun_depth, ivec3(1, 0, levels), 0).r);
    // The square's centre, moved back from the wind's frame to the scene's at this time.
    centre -= windOffset().xz;
    float per_level = float(levels - 1) / (cloud_top - cloud_bottom);
    float depth = float(size.z);
    vec3 scale = vec3(vec2(1.0 / sunDepthHalfSize()), per_level / depth);
    vec3 offset = vec3(-centre / sunDepthHalfSize(), (0.5 - cloud_bottom * per_level) / depth);
    return SunDepthGrid(scale, offset, (float(levels) - 0.5) / depth);
}

// The baked fast light march's optical depth at scene position p inside the cloud layer (the grid's
// heights are altitudes: with CURVED_EARTH its levels are shells, as the layer is).
float bakedLightOpticalDepth(vec3 p, SunDepthGrid grid) {
    vec3 coord = vec3(p.xz, altitudeOf(p)) * grid.scale + grid.offset;
    coord = vec3(0.5 + 0.5 * sunDepthWarp(coord.xy), min(coord.z, grid.max_level));
    return textureLod(sun_depth, coord, 0.0).r * (density * extinction * light_absorption);
}
#endif

float lightOpticalDepth(vec3 p, vec3 sun) {
#ifndef MARCH_FIXED_ONLY
    if (march_mode != 0) return fastLightOpticalDepth(p, sun, fastLightOpaqueDepth());
#endif
    float to_top = (cloud_top - altitudeOf(p)) / max(sun.y, 0.05);
    float reach = min(to_top, light_distance);
    float depth = 0.0;
    float dt = reach / float(light_steps);
    for (int i = 0; i < light_steps; ++i) {
        depth += cloudDensity(p + sun * ((float(i) + 0.5) * dt), LIGHT_MARCH_DETAIL) * dt;
    }
    return depth * extinction * light_absorption;
}

// Source radiance J at p with density `cloud` (see integrateStep) for a light march already done
// (light_depth: its optical depth): sun times the phase function, plus ambient sky light.
vec3 inScatteredGivenDepth(vec3 p, float cloud, vec3 sun, float cos_theta, float phase, float light_depth) {
    float sigma = cloud * extinction;
    float sun_transmittance = saturate((beer(light_depth) - darkness_threshold) / (1.0 - darkness_threshold));
    if (use_powder) {
        // Powder darkens thin, sun-facing edges; it fades out when looking toward the sun.
        sun_transmittance *= mix(1.0, powder(2.0 * light_depth + sigma * 0.05), 0.5 - 0.5 * cos_theta);
    }
#ifdef PHYSICAL_SKY
    // The sky's mean radiance over the upper hemisphere (sky_ambient, baked per frame), occluded
    // toward the bottom of the layer (a cheap sky occlusion: a quarter at the base), and the sun
    // through the air above the sample.
    vec3 ambient = ambient_strength * texelFetch(sky_ambient, ivec2(0), 0).rgb * mix(0.25, 1.0, heightFraction(altitudeOf(p)));
    vec3 q = atmospherePoint(p);
    return sun_color * sun_intensity * transmittanceToSpace(length(q), dot(q, sun) / length(q)) * phase * sun_transmittance + ambient;
#else
    vec3 ambient = ambient_strength * mix(sky_horizon * 0.25, sky_zenith, heightFraction(p.y));
    // Uniform sky light scattered by any normalised phase function gives back the sky radiance.
    return sun_color * sun_intensity * phase * sun_transmittance + ambient;
#endif
}

// inScatteredGivenDepth after the light march toward the sun; light_depth: its optical depth (returned).
vec3 inScattered(vec3 p, float cloud, vec3 sun, float cos_theta, float phase, out float light_depth) {
    light_depth = lightOpticalDepth(p, sun);
    return inScatteredGivenDepth(p, cloud, sun, cos_theta, phase, light_depth);
}


#include "sunlight_kernel.glsl"

// Interleaved gradient noise (Jimenez 2014) in [0, 1) at a pixel: neighbouring pixels get well spread
// values, so the jittered start offsets read as fine, even grain rather than white noise. `frame`
// shifts the pattern for temporal accumulation (0 for a still picture).
float interleavedGradientNoise(vec2 pixel, int frame) {
    pixel += 5.588238 * float(frame & 63);
    return fract(52.9829189 * fract(dot(pixel, vec2(0.06711056, 0.00583715))));
}

// Running state of a view march: radiance in-scattered so far, transmittance, and the opacity-weighted
// distance (for the haze); with marchOctaves() > 1 also the multiple-scattering octaves' radiance and
// view transmittances (lib/multiple_scattering.glsl).
struct MarchState { vec3 radiance; float transmittance; float weighted_distance; OctaveTransmittance octaves; };

// Whether the rest of the ray can still matter: octave 0 (and, with octaves, the least attenuated one)
// above min_transmittance.
bool marchStillVisible(MarchState s, float min_transmittance) {
    if (s.transmittance >= min_transmittance) return true;
    return marchOctaves() > 1 && octaveMinTransmittanceKept(s.octaves, marchOctaves()) >= min_transmittance;
}

// Octave 0 of a view-ray sample at distance t, step length dt, density `cloud`, source radiance
// `source`: the radiance, transmittance and opacity-weighted distance.
void accumulateSample(inout MarchState s, float t, float dt, float cloud, vec3 source) {
    float before = s.transmittance;
    integrateStep(integrator, s.radiance, s.transmittance, source, cloud * extinction, albedo, dt);
    s.weighted_distance += (before - s.transmittance) * t;
}

// One view-ray sample at distance t with step length dt and density `cloud` (> 0).
void addSample(inout MarchState s, vec3 ro, vec3 rd, float t, float dt, float cloud, vec3 sun,
               float cos_theta, float phase) {
    float light_depth;
    vec3 p = ro + rd * t;
    vec3 source = inScattered(p, cloud, sun, cos_theta, phase, light_depth);
    if (ms_model == 2) {
        float kernel_sum = msKernelTerm(light_depth);
        for (int k = 0; k < MS_KERNEL_POINTS; ++k) {
            vec3 q = msKernelPoint(p, k);
            kernel_sum += msKernelWeight(q) * msKernelTerm(lightOpticalDepth(q, sun));
        }
        source += msKernelRadiance(p, sun, kernel_sum, cos_theta);
    }
    accumulateSample(s, t, dt, cloud, source);
    if (marchOctaves() > 1) {
        integrateOctaves(s.octaves, marchOctaves(), light_depth, cos_theta, g_forward, g_back, back_scatter,
                         cloud * extinction, albedo, dt, ms_attenuation, ms_contribution, ms_eccentricity);
    }
}

// The paper's march: view_steps equal steps over [t_enter, t_exit], full density at each, no early exit.
void marchFixed(inout MarchState s, vec3 ro, vec3 rd, float t_enter, float t_exit, float jitter, vec3 sun,
                float cos_theta, float phase) {
    float dt = (t_exit - t_enter) / float(view_steps);
    for (int i = 0; i < view_steps; ++i) {
        float t = t_enter + (float(i) + jitter) * dt;
        float cloud = cloudDensity(ro + rd * t, true);
        if (cloud > 0.0) addSample(s, ro, rd, t, dt, cloud, sun, cos_theta, phase);
    }
}

// Below this view transmittance the rest of the ray changes the pixel by under 1 % of its brightness.
#ifndef FAST_MIN_TRANSMITTANCE
#define FAST_MIN_TRANSMITTANCE 0.01
#endif
// Empty space is crossed in steps this many times the fine step, with the cheap density (no detail).
#ifndef FAST_EMPTY_STEP_FACTOR
#define FAST_EMPTY_STEP_FACTOR 3.0
#endif
// Fine samples in a row without cloud before going back to empty-space steps.
#ifndef FAST_EMPTY_RUN
#define FAST_EMPTY_RUN 4
#endif

// Fine step length at distance t: the layer's thickness over view_steps, growing linearly with t
// (a pixel's footprint does), doubling every step_growth km.
float fastStepLength(float t) {
    return (cloud_top - cloud_bottom) / float(view_steps) * (1.0 + max(t, 0.0) / step_growth);
}

// One fast-march sample (addSample for march_mode 1) with what depends only on the ray computed once
// by marchFast: `light` and the octaves' terms k.
#ifdef SUN_DEPTH
#define LIGHT_CONTEXT SunDepthGrid
#else
#define LIGHT_CONTEXT float
#endif
// light: the baked grid (SUN_DEPTH, sunDepthGrid) or the optical depth the light march stops past
// (fastLightOpaqueDepth).
void addSampleFast(inout MarchState s, vec3 ro, vec3 rd, float t, float dt, float cloud, vec3 sun,
                   float cos_theta, float phase, LIGHT_CONTEXT light, OctaveTerms k) {
    vec3 p = ro + rd * t;
#ifdef SUN_DEPTH
    float light_depth = bakedLightOpticalDepth(p, light);
#else
    float light_depth = fastLightOpticalDepth(p, sun, light);
#endif
    vec3 source = inScatteredGivenDepth(p, cloud, sun, cos_theta, phase, light_depth);
    if (ms_model == 2) {
        float kernel_sum = msKernelTerm(light_depth);
        for (int k = 0; k < MS_KERNEL_POINTS; ++k) {
            vec3 q = msKernelPoint(p, k);
#ifdef SUN_DEPTH
            kernel_sum += msKernelWeight(q) * msKernelTerm(bakedLightOpticalDepth(q, light));
#else
            kernel_sum += msKernelWeight(q) * msKernelTerm(fastLightOpticalDepth(q, sun, light));
#endif
        }
        source += msKernelRadiance(p, sun, kernel_sum, cos_theta);
    }
    accumulateSample(s, t, dt, cloud, source);
    if (marchOctaves() > 1) integrateOctavesWith(s.octaves, marchOctaves(), k, light_depth, cloud * extinction, dt);
}

#ifdef FAST_SPAN
// FAST_SPAN (the scene's half-resolution march): [t_enter, t_exit] narrowed to where the rays of the
// span pass (cloud_span.frag.glsl, a quarter of the output's resolution) in the 3x3 texels about this
// pixel found cloud, widened by FAST_SPAN_MARGIN long steps on each side (a cloud can begin just past
// the last empty long step). The walk through the empty space before the first cloud and after the
// last, which the march would take with long steps too, is taken once for 4 of its pixels; where
// no ray about a pixel met cloud the pixel is not marched at all.
#ifndef FAST_SPAN_MARGIN
#define FAST_SPAN_MARGIN 2.0
#endif
void clipToCloudSpan(inout float t_enter, inout float t_exit) {
    ivec2 size = textureSize(cloud_span, 0), last = size - 1;
    ivec2 centre = ivec2(gl_FragCoord.xy / iResolution.xy * vec2(size));
    vec2 span = vec2(1e30, -1e30);
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x) {
            vec2 there = texelFetch(cloud_span, clamp(centre + ivec2(x, y), ivec2(0), last), 0).xy;
            span = vec2(min(span.x, there.x), max(span.y, there.y));
        }
    if (span.x > span.y) { t_exit = t_enter; return; }  // no cloud about this pixel
    t_enter = max(t_enter, span.x - FAST_SPAN_MARGIN * FAST_EMPTY_STEP_FACTOR * fastStepLength(span.x));
    t_exit = min(t_exit, span.y + FAST_SPAN_MARGIN * FAST_EMPTY_STEP_FACTOR * fastStepLength(span.y));
}
#endif

// Fine samples the fast march finds before it lights them (marchFast); a ray with more takes
// several rounds.
#ifndef FAST_BATCH
#define FAST_BATCH 16
#endif

// The fast march: long cheap steps (no detail, no light march) until the density is non-zero, then a
// step back and fine steps with the full density; back to long steps after FAST_EMPTY_RUN empty fine
// samples; step length growing with distance; stop below FAST_MIN_TRANSMITTANCE. The jitter offsets
// the first sample by a fraction of the first step.
// It runs in two loops, a round at a time: the first finds up to FAST_BATCH fine samples with one
// density a step (the view transmittance, which decides where the march stops, needs only the
// densities), the second lights them (light march, phase, octaves). A CPU's vector units and a GPU's
// SIMD groups run every side of a branch that any lane takes, and llvmpipe runs them even when no
// lane does (a loop at least once): with the long step, the fine step and the lighting in one loop
// body, every step paid for all three. The same samples in the same order as that loop: the same
// image, bit for bit; the march costs 0.6x the single loop's.
void marchFast(inout MarchState s, vec3 ro, vec3 rd, float t_enter, float t_exit, float jitter, vec3 sun,
               float cos_theta, float phase) {
#ifdef FAST_SPAN
    clipToCloudSpan(t_enter, t_exit);
#endif
#ifdef SUN_DEPTH
    SunDepthGrid light = sunDepthGrid();
#else
    float light = fastLightOpaqueDepth();
#endif
    OctaveTerms k = octaveTerms(marchOctaves(), cos_theta, g_forward, g_back, back_scatter, albedo, ms_attenuation,
                                ms_contribution, ms_eccentricity);
    float t = t_enter + jitter * fastStepLength(t_enter) * FAST_EMPTY_STEP_FACTOR;
    int empty_run = FAST_EMPTY_RUN;  // start with long steps
    float last_empty = t_enter;
    // The view transmittance of octave 0 and of the least attenuated octave, as accumulateSample and
    // integrateOctavesWith will work them out (marchStillVisible).
    int last_octave = clamp(marchOctaves(), 1, MS_MAX_OCTAVES) - 1;
    float view_t = s.transmittance, octave_t = octaveMinTransmittanceKept(s.octaves, marchOctaves());
    float sample_t[FAST_BATCH], sample_dt[FAST_BATCH], sample_cloud[FAST_BATCH];
    bool more = true;
    for (int round = 0; round < 256 && more; ++round) {
        // 1. Where the fine samples are and their densities: one density a step, the detail only on
        // fine steps.
        int count = 0;
        more = false;
        for (int i = 0; i < 4096; ++i) {
            bool visible = view_t >= FAST_MIN_TRANSMITTANCE || (marchOctaves() > 1 && octave_t >= FAST_MIN_TRANSMITTANCE);
            if (t >= t_exit || !visible) break;
            if (count == FAST_BATCH) { more = true; break; }
            float fine = fastStepLength(t);
            bool long_step = empty_run >= FAST_EMPTY_RUN;
            float cloud = cloudDensity(ro + rd * t, !long_step);
            if (long_step) {
                if (cloud > 0.0) {
                    // Cloud starts somewhere in the last long step: go back and sample it finely.
                    empty_run = 0;
                    t = max(last_empty, t - fine * FAST_EMPTY_STEP_FACTOR) + fine;
                } else {
                    last_empty = t;
                    t += fine * FAST_EMPTY_STEP_FACTOR;
                }
            } else if (cloud > 0.0) {
                empty_run = 0;
                sample_t[count] = t;
                sample_dt[count] = fine;
                sample_cloud[count] = cloud;
                ++count;
                float sigma_dt = cloud * extinction * fine;
                view_t *= exp(-sigma_dt);
                octave_t *= exp(-k.a[last_octave] * sigma_dt);
                t += fine;
            } else {
                ++empty_run;
                last_empty = t;
                t += fine;
            }
        }
        // 2. The light march toward the sun and the lighting of each, in order.
        for (int j = 0; j < FAST_BATCH; ++j) {
            if (j >= count) break;
            addSampleFast(s, ro, rd, sample_t[j], sample_dt[j], sample_cloud[j], sun, cos_theta, phase, light, k);
        }
    }
}

// The first stretch [t_enter, t_exit] of the view ray (ro, unit rd) inside the cloud layer, cut at
// max_distance; t_exit <= t_enter where the ray meets none of it.
void layerSpan(vec3 ro, vec3 rd, out float t_enter, out float t_exit) {
#ifdef CURVED_EARTH
    // The layer is the shell between radii planet_radius + cloud_bottom and + cloud_top about the
    // planet's centre, cut at max_distance; the first stretch of the ray inside it. A ray that meets
    // the ground first sees no clouds.
    vec3 centre_to_ro = ro + vec3(0.0, planet_radius, 0.0);
    float b = dot(centre_to_ro, rd), c0 = dot(centre_to_ro, centre_to_ro);
    float r_in = planet_radius + cloud_bottom, r_out = planet_radius + cloud_top;
    float disc_out = b * b - c0 + r_out * r_out, disc_in = b * b - c0 + r_in * r_in;
    float disc_ground = b * b - c0 + planet_radius * planet_radius;
    t_enter = 0.0;
    t_exit = 0.0;
    if (disc_out > 0.0 && !(disc_ground > 0.0 && -b - sqrt(disc_ground) > 0.0 && c0 < r_in * r_in)) {
        float out_near = -b - sqrt(disc_out), out_far = -b + sqrt(disc_out);
        if (c0 < r_in * r_in) {  // below the layer: from leaving the inner sphere to leaving the outer
            t_enter = -b + sqrt(max(disc_in, 0.0));
            t_exit = out_far;
        } else {
            t_enter = max(out_near, 0.0);
            float in_near = disc_in > 0.0 ? -b - sqrt(disc_in) : -1.0;
            t_exit = in_near > t_enter ? in_near : out_far;
        }
        t_exit = min(t_exit, max_distance);
    }
#else
    // The layer is the slab cloud_bottom < y < cloud_top, cut at max_distance.
    float t_bottom = (cloud_bottom - ro.y) / rd.y, t_top = (cloud_top - ro.y) / rd.y;
    t_enter = max(min(t_bottom, t_top), 0.0);
    t_exit = min(max(t_bottom, t_top), max_distance);
    if (abs(rd.y) < 1e-5) { t_enter = 0.0; t_exit = (ro.y > cloud_bottom && ro.y < cloud_top) ? max_distance : 0.0; }
#endif
}

// Where cloud is along the view ray (ro, unit rd) for the fast march's span pass
// (cloud_span.frag.glsl): the first and last of its long steps (FAST_EMPTY_STEP_FACTOR fine steps,
// from the layer's entry, no jitter) at which the density without detail is non-zero, km;
// (1e30, -1e30) where none is. The detail only erodes, so a zero there is a zero with it too.
vec2 cloudSpan(vec3 ro, vec3 rd) {
    float t_enter, t_exit;
    layerSpan(ro, rd, t_enter, t_exit);
    vec2 span = vec2(1e30, -1e30);
    float t = t_enter;
    for (int i = 0; i < 4096; ++i) {
        if (t >= t_exit) break;
        if (cloudDensity(ro + rd * t, false) > 0.0) span = vec2(min(span.x, t), t);
        t += fastStepLength(t) * FAST_EMPTY_STEP_FACTOR;
    }
    return span;
}

// The cloud layer seen along the view ray (ro, unit rd): rgb = in-scattered radiance with the haze
// applied (premultiplied, add transmittance * sky behind it), a = view transmittance through the
// clouds. cloud_distance: opacity-weighted distance to the clouds, km (where there are
// none: the middle of the ray's span through the layer, or max_distance), for the haze and reprojection.
vec4 marchCloudLayer(vec3 ro, vec3 rd, float jitter, out float cloud_distance) {
    vec3 sun = normalize(sun_dir);
    float t_enter, t_exit;
    layerSpan(ro, rd, t_enter, t_exit);

    MarchState s = MarchState(vec3(0.0), 1.0, 0.0, startOctaves());
    if (t_exit > t_enter) {
        float cos_theta = dot(rd, sun);
        float phase = phaseDualHG(cos_theta, g_forward, g_back, back_scatter);
#if defined(MARCH_FIXED_ONLY)
        marchFixed(s, ro, rd, t_enter, t_exit, jitter, sun, cos_theta, phase);
#elif defined(MARCH_FAST_ONLY)
        marchFast(s, ro, rd, t_enter, t_exit, jitter, sun, cos_theta, phase);
#else
        if (march_mode == 0) marchFixed(s, ro, rd, t_enter, t_exit, jitter, sun, cos_theta, phase);
        else marchFast(s, ro, rd, t_enter, t_exit, jitter, sun, cos_theta, phase);
#endif
    }
    if (marchOctaves() > 1) {
#ifdef PHYSICAL_SKY
        vec3 mid = atmospherePoint(ro + rd * (t_exit > t_enter ? 0.5 * (t_enter + t_exit) : 0.0));
        vec3 octave_sun = sun_color * sun_intensity * transmittanceToSpace(length(mid), dot(mid, sun) / length(mid));
#else
        vec3 octave_sun = sun_color * sun_intensity;
#endif
        s.radiance += octaveRadiance(s.octaves, marchOctaves(), octave_sun, s.transmittance, ms_thickness);
    }
    // Aerial perspective: distant clouds fade into the horizon haze.
    float opacity = 1.0 - s.transmittance;
    // Without clouds: the middle of the ray's span through the layer, where clouds moving in would be.
    float empty_distance = t_exit > t_enter ? 0.5 * (t_enter + t_exit) : max_distance;
    cloud_distance = opacity > 0.0 ? s.weighted_distance / opacity : empty_distance;
#ifdef PHYSICAL_SKY
    // Aerial perspective: the air between the camera and the clouds, from the same atmosphere.
    vec3 air_transmittance;
    vec3 air = atmosphereSegment(atmospherePoint(ro), rd, sun, cloud_distance, 12, air_transmittance);
    return vec4(s.radiance * air_transmittance + opacity * air, s.transmittance);
#else
    float haze = 1.0 - exp(-cloud_distance / haze_distance);
    return vec4(mix(s.radiance, opacity * sky_horizon, haze), s.transmittance);
#endif
}

// Linear radiance toward rd: the clouds (from marchCloudLayer) over the sky.
vec3 composeOverSky(vec4 clouds, vec3 rd) { return clouds.rgb + clouds.a * skyRadiance(rd, normalize(sun_dir)); }

// Start offset in [0, 1) of a pixel's samples: mode 0 white noise (the paper has none; it trades
// banding for noise), mode 1 interleaved gradient noise.
float rayJitter(vec2 pixel, int frame) {
    if (march_mode == 0) return hash_to_unit(uint(pixel.x) * 1973u + uint(pixel.y) * 9277u);
    return interleavedGradientNoise(floor(pixel), frame);
}
