// Everything a path-traced pixel depends on, folded into one vec4 (density_grid_path): when it
// differs from the previous frame's (kept in the 1x1 target `settings`), accumulation restarts, so
// `live` shows the new settings converge instead of blending them into the old mean. No main.
vec4 pathSettings() {
    vec4 camera = uInvViewProjection * vec4(0.31, 0.57, 0.73, 1.0) + uInvViewProjection * vec4(-0.67, 0.23, -0.41, 1.0);
    return vec4(sigma_t + 3.1 * albedo + 5.3 * g + 7.7 * sun_irradiance + 11.3 * float(max_bounces),
                dot(normalize(sun_dir), vec3(1.0, 13.0, 169.0)) + 17.0 * float(seed) + (pixel_jitter ? 0.5 : 0.0),
                dot(camera, vec4(1.0, 3.0, 7.0, 11.0)) + dot(uCameraPos, vec3(1.0, 13.0, 169.0)),
                0.0);
}
