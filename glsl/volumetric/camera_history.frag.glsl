// Temporal scene: remembers this frame's camera for the next frame's reprojection. Writes the 4x1
// target `camera` (ping-pong): texel i = column i of uProjection * uView. The resolve pass runs
// before this one, so it reads the previous frame's camera.
void main() {
    mat4 view_projection = uProjection * uView;
    fragColor = view_projection[int(gl_FragCoord.x)];
}
