// Phantom history, step 1: copy this frame into tile (iFrame % history_length) of the
// `history` atlas (HISTORY_TILES_X tiles per row, each the output size; the scene sizes the
// atlas to hold 16).
// The pass runs with clear = false and discards every other tile, so older frames stay.
// Alpha holds a frame stamp (see historyStamp) so the blend can tell a tile's frame.
#include "phantom_stamp.glsl"

void main() {
    ivec2 tileSize = textureSize(current, 0);
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 tile = texel / tileSize;
    int slot = iFrame % history_length;
    if (tile != ivec2(slot % HISTORY_TILES_X, slot / HISTORY_TILES_X)) discard;
    fragColor = vec4(texelFetch(current, texel - tile * tileSize, 0).rgb, historyStamp(iFrame));
}
