// Frame stamps of the phantom history atlas. No main.

// Stamp of a frame, 1..2048: whole numbers an rgba16f channel holds exactly, never 0, so a
// fresh (zeroed) tile or one left from another history_length or a resize never matches.
float historyStamp(int frame) { return float(frame % 2048 + 1); }
