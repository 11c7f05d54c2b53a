// treecode: see treecode_solver.h
