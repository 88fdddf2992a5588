// Stores this frame's settings, texel i = pathSetting(i), in the target `settings` (density_grid_path).
#include "path_settings.glsl"

void main() { fragColor = pathSetting(int(gl_FragCoord.x)); }
