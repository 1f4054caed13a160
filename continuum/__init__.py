"""Continuum model of a biofilm inflating a neo-Hookean gel bonded to glass.

Importing ``continuum`` is cheap: the dolfinx finite-element modules (``continuum.blister``,
``continuum.table``, ``continuum.lame``) are imported only when used, so the growth model and the
shipped energy table work without loading dolfinx.
"""
