"""C code generation of the linear MPC: :func:`~walkopt.codegen.generator.generate` writes a
directory that builds with ``make`` or CMake; :func:`~walkopt.codegen.build.build` compiles one
into a shared library for :class:`walkopt.controllers.CMPC`. The C templates and the solver core
are in the top-level ``codegen/`` folder."""
