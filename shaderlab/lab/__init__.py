"""The frame-loop layer: a `Lab` is a scene running on a GL context, frame by frame.

`lab` is the loop (inputs per frame, the executor, reading targets, reloading on a save);
`inputs` the fixed-step clock of offline frames; `offline` inline animations; `controls` how a
parameter becomes a control and back (shared by the live panel, the notebook view and web pages);
`audio` the music texture; `session` recorded live sessions; `pointer` iMouse and the camera
orbit; `timer` the clocks. It imports the GL layer and everything below it, never a front end.
"""
