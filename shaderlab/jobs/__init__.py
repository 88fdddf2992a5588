"""The jobs layer: work made of many frames or cells, and who does it.

`render` renders a lab's frames into an output in this process, in worker processes or on the
farm; `farm` is the Ray runner; `cells` the units of work every runner shares; `progress` the one
progress reporter. It imports the lab layer and below; the front ends call it.
"""
