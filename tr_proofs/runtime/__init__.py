"""The executable semantics of TeleoR programs (DESIGN.md, "Semantics (pinned)").

Data flows through the modules in this order:

* :mod:`.store`: the belief store, typed ground percept facts in arrival order
  and ``do`` facts;
* :mod:`.solve`: QuLog queries in Prolog order against a store;
* :mod:`.evaluate`: a task call evaluated down to its primitive action tuple;
* :mod:`.control`: the control actions between consecutive tuples;
* :mod:`.percepts`: percept files, read and written;
* :mod:`.simulate`: a run over percept batches, one step per batch.

The Z3 encoding takes this runtime as its reference semantics.

The package re-exports nothing: importing one module (the reference semantics
needs ``solve``, ``evaluate`` and ``store``) runs this file, and a re-export
here would put percept files and simulation runs in the trusted base.
"""
