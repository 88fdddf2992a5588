// Sphere tracing (paper Algorithm 1) and shading helpers for SDF scenes: tetrahedron normals,
// iq's improved soft shadow, rim light, sky. No #version, no main.
// The including program defines `float sceneSDF(vec3 p)`: signed distance to the whole scene
// in world units. Ray directions are unit vectors.

float sceneSDF(vec3 p);

// Distance along the ray (ro + t * rd) to the first surface, or -1.0 on a miss.
// A hit is a point closer than epsilon; the march gives up after maxSteps or beyond maxDist.
float sphereTrace(vec3 ro, vec3 rd, float maxDist, int maxSteps, float epsilon) {
    float rayDist = 0.0;
    for (int i = 0; i < maxSteps && rayDist < maxDist; i++) {
        float dist = sceneSDF(ro + rd * rayDist);
        if (dist < epsilon) return rayDist;
        // The SDF is a safe lower bound on the free distance, so step all of it.
        rayDist += dist;
    }
    return -1.0;
}

// Unit surface normal at p from four SDF samples at the corners of a tetrahedron
// (iq), one fewer than central differences; h: sample offset in world units.
vec3 tetrahedronNormal(vec3 p, float h) {
    const vec2 k = vec2(1.0, -1.0);
    return normalize(k.xyy * sceneSDF(p + k.xyy * h) + k.yyx * sceneSDF(p + k.yyx * h)
                   + k.yxy * sceneSDF(p + k.yxy * h) + k.xxx * sceneSDF(p + k.xxx * h));
}

// Lambert term; normal, lightDir: unit vectors, lightDir pointing toward the light.
float diffuse(vec3 normal, vec3 lightDir) { return max(dot(normal, lightDir), 0.0); }

// iq's improved soft shadow: 0 (in shadow) .. 1 (lit) along ro + t * lightDir for t in
// [minT, maxT]; hardness: larger is a sharper penumbra (8-32 typical). Estimates the closest
// approach between two SDF samples, which removes the banding of the classic version.
float softShadow(vec3 ro, vec3 lightDir, float minT, float maxT, float hardness) {
    float shade = 1.0;
    float previousDist = 1e20;
    float t = minT;
    for (int i = 0; i < 96 && t < maxT; i++) {
        float dist = sceneSDF(ro + lightDir * t);
        if (dist < 1e-4) return 0.0;
        float y = dist * dist / (2.0 * previousDist);
        float closest = sqrt(max(dist * dist - y * y, 0.0));
        shade = min(shade, hardness * closest / max(t - y, 1e-4));
        previousDist = dist;
        t += dist;
    }
    return clamp(shade, 0.0, 1.0);
}

// Rim light weight (paper sec. 2.3): 1 where the view ray grazes the surface, i.e. where
// |dot(rd, normal)| < threshold, fading over softness so the silhouette does not alias.
float rimLight(vec3 normal, vec3 rd, float threshold, float softness) {
    float facing = abs(dot(normal, rd));
    return 1.0 - smoothstep(threshold - softness, threshold + softness, facing);
}

// Sky radiance seen along rd: zenith-to-horizon gradient plus a sun glow.
// sunDir: unit vector toward the sun. Display-referred colour, roughly 0..1.
vec3 skyColor(vec3 rd, vec3 sunDir) {
    float up = clamp(rd.y, 0.0, 1.0);
    vec3 horizon = vec3(0.78, 0.87, 0.97);
    vec3 zenith = vec3(0.26, 0.50, 0.86);
    vec3 sky = mix(horizon, zenith, pow(up, 0.6));
    float sun = max(dot(rd, sunDir), 0.0);
    sky += vec3(1.0, 0.85, 0.6) * (0.25 * pow(sun, 8.0) + 0.8 * pow(sun, 300.0));
    // Below the horizon fade to a hazy ground colour so a miss never shows black.
    return mix(sky, vec3(0.62, 0.66, 0.70), smoothstep(0.0, -0.3, rd.y));
}
