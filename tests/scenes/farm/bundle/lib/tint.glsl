vec3 tint(vec3 c) { return c.bgr * vec3(1.0, 0.8, 0.6) + vec3(0.0, 0.1, 0.2) * fract(iTime); }
