# The codegen module: not built yet (see its issue).
