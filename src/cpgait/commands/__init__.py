"""Sub-commands of the ``cpgait`` CLI, one module each (see :mod:`cpgait.cli`)."""
