"""Sub-commands of the `handmimic` command line, one module each (thin shells over library functions)."""
