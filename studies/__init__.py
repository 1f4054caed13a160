"""Reproducible studies of the growth model; run each as ``python -m studies.<name>``.

* ``studies.regime_map`` -- regime map of eq. (14) over (M, H) and representative trajectories
  showing the exponents 0, 2/5, 2/7 and 1/5;
* ``studies.contact_angle_vs_agarose`` -- contact angle against agarose concentration for the wild
  type and the adhesin-less mutant at several biofilm sizes;
* ``studies.ode_convergence`` -- Euler's first order and the runtime-against-error comparison of
  Euler and the adaptive integrator.

They use only the public API (``continuum``, ``continuum.model.agarose``) and the shipped FEM table, and
write figures and CSV under ``out/studies/`` (``--out-dir`` to change).
"""
