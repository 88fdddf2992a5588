"""The front ends that are not a window or a notebook: sweep, gallery, compare, bench, `new`
(templates) and `export` (Shadertoy JSON).

Each is a client of the layers below (the lab, jobs, outputs); none is imported by them.
"""
