// The sun's disc in the volumetric scenes' analytic sky (skyRadiance in march.glsl). No main.
// Its radiance over sun_color * sun_intensity toward unit direction rd: 2 on the disc (about 1.4
// degrees across), 0 elsewhere.
float analyticSunDisc(vec3 rd, vec3 sun) { return step(0.99996, dot(rd, sun)) * 2.0; }
