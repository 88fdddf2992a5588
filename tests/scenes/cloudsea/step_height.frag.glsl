// A step height map: h = 1 (a wall reaching the polygon surface) for u < 0.5, h = 0 (the floor, at
// relief depth 1) for u >= 0.5.
void main() { fragColor = vec4(gl_FragCoord.x < 0.5 * iResolution.x ? 1.0 : 0.0, 0.0, 0.0, 1.0); }
