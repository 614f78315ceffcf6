"""The experiments of the paper (arXiv 2311.10863) as part of the package: what ``skillweave
demo`` and ``skillweave reproduce`` run.

* :mod:`skillweave.paper.demo`: the README's demo (the Sec. V task with the shipped skills, then
  the built-in ``corridor`` scenario with go-to-point stand-ins);
* :mod:`skillweave.paper.reproduce`: Sec. V, Appendices A-B and the sim-to-real study, with
  ``report.md`` and the figures;
* :mod:`skillweave.paper.table1`: Table 1 for a skills folder, and the closed-loop check of the
  paper's task legs;
* :mod:`skillweave.paper.layout_study`: a candidate layout of the ``paper`` scenario against the
  M/ε trade-off of Sec. V.

The submodules import matplotlib (the ``plots`` extra) and, for the composite policy, the
skills' runtime; they are imported only when a command needs them.
"""
