"""``biofilm predict``: regime, contact angle and basal radius from the agarose concentration."""

from continuum.model import growth, parameters


def configure(parser):
    """Options of ``biofilm predict`` (SI units)."""
    parser.add_argument("--agarose", type=float, required=True, metavar="PERCENT",
                        help="agarose concentration in percent (0.5 means 0.5 %%)")
    parser.add_argument("--eta", type=float, default=parameters.ETA_WILD_TYPE,
                        metavar="PA_S_PER_M",
                        help="substrate friction (default wild type 2e12; 0 = adhesin-less mutant)")
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--volume", type=float, metavar="M3", help="biofilm volume in m^3")
    size.add_argument("--cells", type=float, metavar="N",
                      help=f"number of cells, {parameters.CELL_VOLUME * 1e18:.2f} um^3 each "
                           f"(default {parameters.MATURE_CELLS:g})")
    parser.add_argument("--g", type=float, default=parameters.G_SEED,
                        help="growth rate in 1/s (default 0.6 / h)")
    parser.add_argument("--r-i", dest="r_i", type=float, default=parameters.R_I_SEED,
                        help="initial defect radius in m (default 5e-6)")
    parser.add_argument("--Gamma", type=float, default=parameters.GAMMA_SEED,
                        help="adhesion energy in N/m (default 0.02)")
    parser.add_argument("--method", choices=growth.METHODS, default="adaptive")


def run(args):
    """Return the prediction dictionary of :func:`continuum.model.parameters.predict`."""
    return parameters.predict(args.agarose, args.eta, volume=args.volume, cells=args.cells,
                              g=args.g, r_i=args.r_i, Gamma=args.Gamma, method=args.method,
                              names=OPTIONS)


#: What the error messages call each input: the option as typed.
OPTIONS = {"agarose": "--agarose", "eta": "--eta", "volume": "--volume", "cells": "--cells",
           "g": "--g", "r_i": "--r-i", "Gamma": "--Gamma"}
