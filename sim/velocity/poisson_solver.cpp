// poisson: see poisson_solver.h
