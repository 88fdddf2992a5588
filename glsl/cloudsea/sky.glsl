// Procedural sky shared by the sky pass and the fog of the sea and the terrain. No #version, no main.

// dir: unit view direction (world, y up); sun_dir: unit vector toward the sun. Linear RGB radiance.
vec3 sky_radiance(vec3 dir, vec3 sun_dir, vec3 zenith_color, vec3 horizon_color) {
    float up = max(dir.y, 0.0);
    // Thin haze at the horizon, deeper blue toward the zenith.
    vec3 sky = mix(horizon_color, zenith_color, pow(up, 0.45));
    float toward_sun = max(dot(dir, sun_dir), 0.0);
    sky += vec3(1.0, 0.75, 0.45) * (0.12 * pow(toward_sun, 6.0) + 0.5 * pow(toward_sun, 800.0));
    // Below the horizon: the lit top of the cloud layer seen from afar.
    sky = mix(sky, horizon_color * 1.05, smoothstep(0.0, -0.08, dir.y));
    return sky;
}

// The sun disk with a soft limb; angular_radius in radians.
vec3 sun_disk(vec3 dir, vec3 sun_dir, float angular_radius) {
    // The chord |dir - sun_dir| equals the angle for small angles and keeps float precision near the sun.
    float angle = length(dir - sun_dir);
    return vec3(1.0, 0.92, 0.8) * 12.0 * smoothstep(angular_radius * 1.15, angular_radius * 0.85, angle);
}

// Filmic tone map (Narkowicz's ACES fit) and gamma: linear radiance times exposure -> display value.
vec3 sky_tonemap(vec3 c, float exposure) {
    c *= exposure;
    c = clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
    return pow(c, vec3(1.0 / 2.2));
}
