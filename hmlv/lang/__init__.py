"""The Alchemy language front end: ``.mln`` and ``.db`` files to ASTs and back.

* :mod:`hmlv.lang.api` -- :func:`~hmlv.lang.api.load_mln`, :func:`~hmlv.lang.api.load_db`,
  :func:`~hmlv.lang.api.parse_mln`, :func:`~hmlv.lang.api.parse_db`;
* :mod:`hmlv.lang.ast` -- the frozen AST node classes;
* :mod:`hmlv.lang.parser` / ``mln.lark`` -- the ``.mln`` grammar and transformer;
* :mod:`hmlv.lang.database` / ``db.lark`` -- the ``.db`` reader (regex fast path);
* :mod:`hmlv.lang.program` -- include resolution and the :class:`~hmlv.lang.program.Program`;
* :mod:`hmlv.lang.writer` -- ASTs back to Alchemy text.

Meaning (types, CNF, weights) lives in :mod:`hmlv.ground.compile`.
"""
