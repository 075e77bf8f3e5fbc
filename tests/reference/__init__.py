"""Independent reference models used by the tests to check vibmodel's screw model.

Nothing here imports vibmodel: these are separately written "truths".

- :mod:`frame_fe` -- 3-D Euler-Bernoulli frame finite elements (direct stiffness
  method, exact master-slave release of joints, exact static condensation).
- :mod:`opensees_platform` -- the same platform stiffness computed with OpenSeesPy.
- :mod:`strut_fe` (with :mod:`strut_assembly`, :mod:`strut_spec`) -- frame FE with bar mass
  (consistent mass, h-refinement and Richardson extrapolation), joint springs/dampers, flexures and
  rigid base motion: modes and transmissibility of real struts (issue 25).
- :func:`frame_fe.paper_doc` -- the paper's worked example (consistent reading)
  as a ``vibmodel/1`` platform-file dict.
"""
