"""Domains, CNF and grounding: from a parsed program and evidence to flat CSR arrays.

* :mod:`hmlv.ground.model` — the compiled first-order model (contract with ``hmlv.lang``).
* :mod:`hmlv.ground.compile` — ``compile_model`` / ``compile_program``: types, CNF, weights.
* :mod:`hmlv.ground.grounder` — ``ground``: joins, evidence simplification, pruning.
* :mod:`hmlv.ground.network` — the ``GroundNetwork`` every algorithm reads.
"""
