// Everything a path-traced pixel depends on, as PATH_SETTINGS_TEXELS vec4s of the raw uniform
// values (density_grid_path): when any differs from the previous frame's (kept in the
// PATH_SETTINGS_TEXELS x 1 target `settings`), accumulation restarts, so `live` shows the new
// settings converge instead of blending them into the old mean. Values are copied, never combined
// by arithmetic: two shaders computing the same sum may round it differently (a compiler is free to
// fuse a multiply and an add in one and not in the other), and an exact comparison of such sums
// would restart the accumulation every frame. No main.
#define PATH_SETTINGS_TEXELS 8

vec4 pathSetting(int texel) {
    if (texel == 0) return vec4(sigma_t, albedo, g, sun_irradiance);
    if (texel == 1) return vec4(sun_dir, float(max_bounces));
    if (texel == 2) return vec4(float(seed), pixel_jitter ? 1.0 : 0.0, box_size.xy);
    if (texel == 3) return vec4(uCameraPos, box_size.z);
    return uInvViewProjection[clamp(texel - 4, 0, 3)];
}
