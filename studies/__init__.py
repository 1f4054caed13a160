"""Reproducible studies composing the public API into figures and tables; run each as
``python -m studies.<name>``.

* ``studies.energy_function`` -- the shipped f(x) table with its error bars, the small-x limit 3/4
  and the fitted large-x asymptote;
* ``studies.regime_map`` -- regime map of eq. (14) over (M, H) and representative trajectories
  showing the exponents 0, 2/5, 2/7 and 1/5;
* ``studies.contact_angle_vs_agarose`` -- contact angle against agarose concentration for the wild
  type and the adhesin-less mutant at several biofilm sizes;
* ``studies.ode_convergence`` -- Euler's first order and the runtime-against-error comparison of
  Euler and the adaptive integrator;
* ``studies.fit_example`` -- the inverse problem on a synthetic data set made by the forward model:
  estimates of r_i, Gamma and eta against the truth;
* ``studies.cohesive_vs_energy_model`` -- finite-element cohesive-zone trajectories r_b(V) against
  the energy model as the interface strength grows (dolfinx);
* ``studies.delamination_bifurcation`` -- does a tough defect edge or a random toughness make the
  cohesive-zone model jump between dome and lens? (dolfinx);
* ``studies.agents_vs_continuum`` -- agent-based colonies against eq. (14) for a soft and a stiff gel;
* ``studies.agent_regimes`` -- the cavitation, delamination and friction-limited points grown by the
  agents over several seeds, against eq. (14) and the cohesive FE model with the agents' parameters;
* ``studies.fe_regime_map`` -- the cohesive FE model's regimes on a 5 x 5 (M, H) grid against eq. (14).

Every study takes the same options: ``--out-dir DIR`` (default ``out/studies`` or
``out/studies/<name>``), ``--quick`` (a small, fast version of the same computation, what the tests
run) and ``--help``; ``main(argv=None)`` runs it in-process and returns a dict of its headline
numbers. The studies that run many independent paths (the finite-element studies,
``agents_vs_continuum`` and ``agent_regimes``) make them the points of a :func:`biofilm.sweep.run_sweep` sweep: a record
per path under their output folder (a rerun reuses the finished ones), spread over the workers when
started as ``mpirun -n N python -m mpi4py.futures -m studies.<name>`` and run one after another
otherwise (docs/sweeps.md). Only public names of the packages are used.
"""

import argparse
import os

__all__ = ["option_parser", "OUT_ROOT"]

#: Where the studies write unless told otherwise.
OUT_ROOT = os.path.join("out", "studies")


def option_parser(doc, name=None, quick_help="a small, fast version of the same computation"):
    """The option set every study shares: ``--out-dir`` and ``--quick``; ``--help`` shows ``doc``.

    ``name`` set: the default output folder is ``out/studies/<name>`` (studies writing several
    files), else ``out/studies``. A study adds its own options to the returned parser.
    """
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out-dir", default=os.path.join(OUT_ROOT, name) if name else OUT_ROOT,
                   help="output folder (default %(default)s)")
    p.add_argument("--quick", action="store_true", help=quick_help)
    return p
