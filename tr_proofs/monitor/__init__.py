"""``tr-prove monitor``: a theory's assumptions checked against logged runs.

Data flows through the modules in this order:

* :mod:`.log` (and :mod:`.rosbag`): JSON Lines, CSV and ROS bags read a step
  at a time;
* :mod:`.decode`: text and JSON values to terms, checked against the theory;
* :mod:`.check`: the streaming monitor (conformance of the actions, every
  assumption on the finite trace), through the reference semantics;
* :mod:`.progress`: LTL by formula progression, for the temporal assumptions;
* :mod:`.report`: the table per assumption.

:mod:`.simulated` makes up logs of the paper's robot for the examples, tests
and the benchmark.
"""
