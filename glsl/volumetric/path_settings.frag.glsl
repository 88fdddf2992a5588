// Stores this frame's pathSettings() in the 1x1 ping-pong target `settings` (density_grid_path).
#include "path_settings.glsl"

void main() { fragColor = pathSettings(); }
