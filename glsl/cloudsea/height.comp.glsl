// Cloud-sea height map (paper sec. 1.3): layered Unity gradient noise, drifting with time.
// Written every frame; the sea's vertex stage displaces by it and its fragment stage ray-marches it.
#include "lib/gradient_noise.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, uImageSize.xy))) return;
    vec2 uv = (vec2(texel) + 0.5) / vec2(uImageSize.xy);
    vec2 drift = iTime * wind_speed * normalize(wind_dir);
    float noise = unity_gradient_noise_octaves(uv, noise_scale, noise_octaves, 2.0, noise_gain, drift);
    float h = clamp(0.5 + amplitude * (noise - 0.5), 0.0, 1.0);
    imageStore(height, texel, vec4(h, 0.0, 0.0, 1.0));
}
