// Helpers of the temporal scene (volumetric_clouds_temporal): which pixel of each 4x4 block a frame
// marches, rays and projection at the full output resolution. No main. Needs the camera uniforms.

// Pixel of each 4x4 block marched in frame `frame`: the 4x4 Bayer matrix read in order, so that
// consecutive frames are spread apart and any 4 consecutive frames cover each 2x2 quarter once.
ivec2 bayerOffset(int frame) {
    const ivec2 order[16] = ivec2[16](
        ivec2(0, 0), ivec2(2, 2), ivec2(2, 0), ivec2(0, 2), ivec2(1, 1), ivec2(3, 3), ivec2(3, 1), ivec2(1, 3),
        ivec2(1, 0), ivec2(3, 2), ivec2(3, 0), ivec2(1, 2), ivec2(0, 1), ivec2(2, 3), ivec2(2, 1), ivec2(0, 3));
    return order[frame & 15];
}

// World-space unit direction through pixel coordinate `pixel` (centres at +0.5) of an image of
// `resolution` pixels (cameraRayDir for a target other than the one the pass writes).
vec3 rayDirAtPixel(vec2 pixel, vec2 resolution) {
    vec2 ndc = pixel / resolution * 2.0 - 1.0;
    vec4 near_point = uInvViewProjection * vec4(ndc, -1.0, 1.0);
    vec4 far_point = uInvViewProjection * vec4(ndc, 1.0, 1.0);
    return normalize(far_point.xyz / far_point.w - near_point.xyz / near_point.w);
}

// Texture coordinate (0..1 over the image) where world point q appears through the camera whose
// projection times view matrix is view_projection; outside [0, 1] when off screen or behind it.
vec2 projectToUvWith(mat4 view_projection, vec3 q) {
    vec4 clip = view_projection * vec4(q, 1.0);
    if (clip.w <= 0.0) return vec2(-1.0);
    return clip.xy / clip.w * 0.5 + 0.5;
}

// projectToUvWith through this frame's camera.
vec2 projectToUv(vec3 q) { return projectToUvWith(uProjection * uView, q); }
