// Camera rays from the runner's uniforms (uInvViewProjection, uCameraPos). No #version, no main.

// World-space unit direction of the ray through pixel coordinate fragCoord (pixel centres at +0.5).
vec3 cameraRayDir(vec2 fragCoord) {
    vec2 ndc = fragCoord / iResolution.xy * 2.0 - 1.0;
    vec4 nearPoint = uInvViewProjection * vec4(ndc, -1.0, 1.0);
    vec4 farPoint = uInvViewProjection * vec4(ndc, 1.0, 1.0);
    return normalize(farPoint.xyz / farPoint.w - nearPoint.xyz / nearPoint.w);
}

// World-space ray origin: the camera position.
vec3 cameraRayOrigin() { return uCameraPos; }
