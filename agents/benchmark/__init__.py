"""The flutter-suppression benchmark protocol (``agents/protocol.md``), by topic.

* :mod:`~agents.benchmark.protocol`: the versioned protocol and its cases;
* :mod:`~agents.benchmark.rollout`: one batched run of a controller over cases;
* :mod:`~agents.benchmark.metrics`: per-run metrics and the per-controller aggregate;
* :mod:`~agents.benchmark.baselines`: the passive and classical baselines by name;
* :mod:`~agents.benchmark.report`: the markdown tables and the written outputs;
* :mod:`~agents.benchmark.plots`: the figures.

:mod:`agents.evaluate` runs them (``evaluate``) and is the command line.
"""
