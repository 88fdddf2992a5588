// Legacy and offline names: iGlobalTime, iMouse (Shadertoy's click signs).
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    fragColor = vec4(iGlobalTime / 10.0, iMouse.x / 100.0, iMouse.y / 100.0, 1.0);
    if (fragCoord.x > 1.0) fragColor = vec4(sign(iMouse.z) * 0.5 + 0.5, sign(iMouse.w) * 0.5 + 0.5, abs(iMouse.z) / 100.0, 1.0);
}
